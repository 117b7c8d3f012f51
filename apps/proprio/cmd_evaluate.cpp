// proprio evaluate --run OUT [--dataset DIR]: recomputes OUT/<estimator>/metrics.json for every
// estimator folder of a run against the dataset's ground truth and prints the metric tables
// (docs/evaluation.md). Every metrics.json is computed before any is written.
#include <cstdio>
#include <filesystem>
#include <memory>

#include "commands.hpp"
#include "proprio/core/atomic_output.hpp"
#include "proprio/datasets/io.hpp"
#include "proprio/eval/evaluate.hpp"
#include "proprio/eval/report.hpp"
#include "proprio/eval/run_folder.hpp"

namespace {

namespace fs = std::filesystem;

struct EvaluateArgs {
  std::string dataset;
  std::string run;
  std::vector<std::string> estimators;
  proprio::eval::EvalOptions options;
  bool no_sim3 = false;
};

void evaluateCommand(const EvaluateArgs& args) {
  proprio::eval::EvalOptions options = args.options;
  options.with_sim3 = !args.no_sim3;
  options.validate();
  const fs::path out = args.run;
  const fs::path dataset_dir = args.dataset.empty() ? proprio::eval::runDatasetDir(out) : fs::path(args.dataset);
  const proprio::data::Dataset dataset = proprio::data::readDataset(dataset_dir);
  std::vector<std::string> names = args.estimators.empty() ? proprio::eval::estimatorFolders(out) : args.estimators;
  if (names.empty())
    throw proprio::InputError(proprio::ErrorKind::kIo, out.string(), 0, 0,
                              "no estimator folders (with trajectory.csv) in this run folder");
  std::vector<proprio::eval::ComparisonEntry> results;
  for (const auto& name : names) {
    if (!fs::exists(out / name / "trajectory.csv"))
      throw proprio::InputError(proprio::ErrorKind::kIo, (out / name / "trajectory.csv").string(), 0, 0,
                                "no such estimator output");
    results.push_back({name, out.filename().string(), proprio::eval::evaluateEstimatorFolder(dataset, out, name, options)});
  }
  for (const auto& r : results) proprio::writeFileAtomic(out / r.estimator / "metrics.json", r.metrics.dump(2) + "\n");
  for (const auto& r : results) {
    std::printf("\n== %s (%s, %s) ==\n%s", r.estimator.c_str(), dataset_dir.string().c_str(),
                dataset.meta.terrain.c_str(), proprio::eval::formatMetricsTable(r.metrics).c_str());
    for (const auto& n : r.metrics["notes"]) std::printf("  note: %s\n", n.get<std::string>().c_str());
    std::printf("  wrote %s\n", (out / r.estimator / "metrics.json").string().c_str());
  }
  if (results.size() > 1)
    std::printf("\n%s", proprio::eval::comparisonMarkdown(proprio::eval::buildComparison(results)).c_str());
}

PROPRIO_COMMAND({"evaluate", "Compute metrics.json of every estimator of a run folder against ground truth", 60,
                 [](CLI::App& sub) {
                   auto args = std::make_shared<EvaluateArgs>();
                   sub.add_option("--run", args->run, "Run folder written by `proprio run` (OUT)")->required();
                   sub.add_option("--dataset", args->dataset, "Dataset folder (default: the one in OUT/run.json)");
                   sub.add_option("--estimator", args->estimators, "Only these estimator folders (default: all)");
                   sub.add_option("--start-window", args->options.start_window_s,
                                  "Seconds of the start (yaw + translation) alignment that defines drift")
                       ->capture_default_str();
                   sub.add_option("--max-gap", args->options.max_gap_s,
                                  "Longest estimate step [s] interpolated across")
                       ->capture_default_str();
                   sub.add_option("--contact-window", args->options.contact_window_s,
                                  "Contact events match within this many seconds")
                       ->capture_default_str();
                   sub.add_flag("--no-sim3", args->no_sim3, "Leave out the Sim(3) ATE");
                   sub.callback([args] { evaluateCommand(*args); });
                 }});

}  // namespace
