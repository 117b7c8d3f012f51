#include "proprio/eval/run_folder.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "proprio/core/error.hpp"
#include "proprio/datasets/outputs.hpp"

namespace proprio::eval {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json readJsonFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(ErrorKind::kIo, path.string(), 0, 0, "cannot read the file");
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    return json::parse(ss.str());
  } catch (const json::parse_error& e) {
    throw InputError(ErrorKind::kBadValue, path.string(), 0, 0, std::string("not valid JSON: ") + e.what());
  }
}

/// The run folder's own name ("out" for "runs/out/").
std::string runName(const fs::path& out) {
  fs::path p = fs::absolute(out).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p.filename().string();
}

}  // namespace

json readRunJson(const fs::path& out) {
  const fs::path p = out / "run.json";
  if (!fs::exists(p))
    throw InputError(ErrorKind::kIo, p.string(), 0, 0, "no run.json: not a run folder written by `proprio run`");
  json j = readJsonFile(p);
  if (!j.is_object()) throw InputError(ErrorKind::kBadValue, p.string(), 0, 0, "expected a JSON object");
  return j;
}

fs::path runDatasetDir(const fs::path& out) {
  const json j = readRunJson(out);
  if (!j.contains("dataset") || !j["dataset"].is_string())
    throw InputError(ErrorKind::kMissingKey, (out / "run.json").string(), 0, 0, "expected the key \"dataset\" (a path)");
  fs::path d = j["dataset"].get<std::string>();
  if (d.is_relative()) d = out / d;
  return d;
}

std::vector<std::string> estimatorFolders(const fs::path& out) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(out, ec))
    if (e.is_directory() && fs::exists(e.path() / "trajectory.csv")) names.push_back(e.path().filename().string());
  if (ec) throw InputError(ErrorKind::kIo, out.string(), 0, 0, "cannot list the run folder: " + ec.message());
  std::sort(names.begin(), names.end());
  std::vector<std::string> order;
  if (fs::exists(out / "run.json")) {
    const json j = readRunJson(out);
    if (j.contains("estimators")) {
      const json& e = j["estimators"];
      if (e.is_object())
        for (auto it = e.begin(); it != e.end(); ++it) order.push_back(it.key());
      else if (e.is_array())
        for (const auto& x : e) {
          if (x.is_string())
            order.push_back(x.get<std::string>());
          else if (x.is_object() && x.contains("name") && x["name"].is_string())
            order.push_back(x["name"].get<std::string>());
        }
    }
  }
  std::stable_sort(names.begin(), names.end(), [&](const std::string& a, const std::string& b) {
    const auto ia = std::find(order.begin(), order.end(), a) - order.begin();
    const auto ib = std::find(order.begin(), order.end(), b) - order.begin();
    return ia < ib;
  });
  return names;
}

json evaluateEstimatorFolder(const data::Dataset& dataset, const fs::path& out, const std::string& estimator,
                             const EvalOptions& options) {
  const fs::path dir = out / estimator;
  data::Trajectory traj = data::readTrajectoryCsv(dir / "trajectory.csv");
  traj.estimator = estimator;
  std::optional<data::ContactEstimates> contacts;
  if (fs::exists(dir / "contacts.csv")) contacts = data::readContactsCsv(dir / "contacts.csv");
  json m = evaluateRun(dataset, traj, contacts ? &*contacts : nullptr, options);
  m["dataset"] = fs::absolute(dataset.dir).lexically_normal().string();
  m["run"] = fs::absolute(out).lexically_normal().string();
  return m;
}

std::vector<ComparisonEntry> loadRunMetrics(const fs::path& out) {
  std::vector<ComparisonEntry> entries;
  const std::string run = runName(out);
  for (const auto& name : estimatorFolders(out)) {
    const fs::path p = out / name / "metrics.json";
    if (!fs::exists(p))
      throw InputError(ErrorKind::kIo, p.string(), 0, 0, "no metrics.json: run `proprio evaluate --run " + out.string() + "` first");
    entries.push_back({name, run.empty() ? out.string() : run, readJsonFile(p)});
  }
  if (entries.empty())
    throw InputError(ErrorKind::kIo, out.string(), 0, 0, "no estimator folders (with trajectory.csv) in this run folder");
  return entries;
}

}  // namespace proprio::eval
