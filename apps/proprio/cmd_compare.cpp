// proprio compare OUT... [--out PREFIX]: one table estimator x terrain x metric from the
// metrics.json of every estimator of every run folder, written as PREFIX.md and PREFIX.csv
// (default OUT_first/comparison) and printed (docs/evaluation.md, "Comparison").
#include <cstdio>
#include <filesystem>
#include <memory>

#include "commands.hpp"
#include "proprio/core/atomic_output.hpp"
#include "proprio/eval/report.hpp"
#include "proprio/eval/run_folder.hpp"

namespace {

namespace fs = std::filesystem;

struct CompareArgs {
  std::vector<std::string> runs;
  std::string out;
};

void compareCommand(const CompareArgs& args) {
  std::vector<proprio::eval::ComparisonEntry> entries;
  for (const auto& r : args.runs) {
    auto e = proprio::eval::loadRunMetrics(r);
    entries.insert(entries.end(), e.begin(), e.end());
  }
  const proprio::eval::ComparisonTable table = proprio::eval::buildComparison(entries);
  const std::string md = proprio::eval::comparisonMarkdown(table);
  const std::string csv = proprio::eval::comparisonCsv(table);
  const fs::path prefix = args.out.empty() ? fs::path(args.runs.front()) / "comparison" : fs::path(args.out);
  const fs::path md_path = prefix.string() + ".md";
  const fs::path csv_path = prefix.string() + ".csv";
  proprio::writeFileAtomic(csv_path, csv);
  proprio::writeFileAtomic(md_path, md);
  std::printf("%s\nwrote %s and %s\n", md.c_str(), md_path.string().c_str(), csv_path.string().c_str());
}

PROPRIO_COMMAND({"compare", "Compare estimators across terrains and runs: one Markdown + CSV table", 61,
                 [](CLI::App& sub) {
                   auto args = std::make_shared<CompareArgs>();
                   sub.add_option("runs", args->runs, "Run folders (each with <estimator>/metrics.json)")->required();
                   sub.add_option("--out", args->out, "Output prefix (default: FIRST_RUN/comparison) for .md and .csv");
                   sub.callback([args] { compareCommand(*args); });
                 }});

}  // namespace
