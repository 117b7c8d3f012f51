// proprio plot OUT [OUT2 ...] [--out FIGDIR]: redraws the paper's figures and the error and
// drift plots of one or more run folders as PNG and PDF (default OUT/figures/) by running
// notebooks_export/render.py with Debian's Python (the interpreter that python3-numpy and
// python3-matplotlib are installed for; PROPRIO_PYTHON overrides it).
#include <spawn.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "proprio/core/error.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;

/// Runs argv[0] with argv (no shell); returns its exit status (-1 when it could not start).
int runProcess(const std::vector<std::string>& argv) {
  std::vector<char*> cargv;
  for (const auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
  cargv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, cargv[0], nullptr, nullptr, cargv.data(), environ) != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string pythonInterpreter() {
  const char* env = std::getenv("PROPRIO_PYTHON");
  const std::string python = env && *env ? env : "/usr/bin/python3";
  if (!fs::exists(python))
    throw std::runtime_error("proprio plot needs Debian's Python 3 at " + python +
                             " with python3-numpy and python3-matplotlib (sudo apt-get install python3-numpy "
                             "python3-matplotlib, or ./proprio.sh installs them); PROPRIO_PYTHON selects another "
                             "interpreter");
  if (runProcess({python, "-c", "import numpy, matplotlib"}) != 0)
    throw std::runtime_error(python + " cannot import numpy and matplotlib: install Debian's python3-numpy and "
                             "python3-matplotlib (sudo apt-get install python3-numpy python3-matplotlib, or "
                             "./proprio.sh installs them), or point PROPRIO_PYTHON at an interpreter that has them");
  return python;
}

struct PlotArgs {
  std::vector<std::string> runs;
  std::string out;
};

void plotCommand(const PlotArgs& args) {
  for (const auto& r : args.runs)
    if (!fs::exists(fs::path(r) / "run.json"))
      throw proprio::InputError(proprio::ErrorKind::kIo, (fs::path(r) / "run.json").string(), 0, 0,
                                "no run.json: not a run folder written by `proprio run`");
  const fs::path script = fs::path(PROPRIO_SOURCE_DIR) / "notebooks_export" / "render.py";
  if (!fs::exists(script)) throw std::runtime_error("the figure renderer is missing: " + script.string());
  const std::string python = pythonInterpreter();
  const fs::path figdir = args.out.empty() ? fs::path(args.runs.front()) / "figures" : fs::path(args.out);
  std::vector<std::string> argv{python, script.string()};
  argv.insert(argv.end(), args.runs.begin(), args.runs.end());
  argv.push_back("--out");
  argv.push_back(figdir.string());
  const int rc = runProcess(argv);
  if (rc == 2) throw proprio::InputError(proprio::ErrorKind::kBadValue, args.runs.front(), 0, 0, "render.py rejected the run folder (see above)");
  if (rc != 0) throw std::runtime_error("render.py failed with exit code " + std::to_string(rc));
  std::printf("figures in %s\n", figdir.string().c_str());
}

PROPRIO_COMMAND({"plot", "Draw the paper's figures and the error/drift plots of run folders (PNG + PDF)", 62,
                 [](CLI::App& sub) {
                   auto args = std::make_shared<PlotArgs>();
                   sub.add_option("runs", args->runs, "Run folders written by `proprio run`")->required();
                   sub.add_option("--out", args->out, "Figure folder (default: FIRST_RUN/figures)");
                   sub.callback([args] { plotCommand(*args); });
                 }});

}  // namespace
