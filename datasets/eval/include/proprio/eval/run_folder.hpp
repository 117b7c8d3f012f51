// The run folder written by `proprio run` (docs/evaluation.md, "Run folders"):
//   OUT/run.json                 {"dataset": absolute path, "estimators": {...}, "config": {...}, "version"}
//   OUT/<estimator>/trajectory.csv, trajectory.tum, legodom.csv, contacts.csv, metrics.json
// These helpers find its parts and evaluate them; they read files but never write any.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "proprio/datasets/dataset.hpp"
#include "proprio/eval/evaluate.hpp"
#include "proprio/eval/report.hpp"

namespace proprio::eval {

/// OUT/run.json parsed; InputError(kIo) when missing, kBadValue when it is not a JSON object.
nlohmann::json readRunJson(const std::filesystem::path& out);

/// The dataset folder named by OUT/run.json ("dataset"); InputError(kMissingKey) when absent.
std::filesystem::path runDatasetDir(const std::filesystem::path& out);

/// Estimator sub-folders of OUT that hold a trajectory.csv, sorted by the order of
/// run.json's "estimators" when it lists them, then by name.
std::vector<std::string> estimatorFolders(const std::filesystem::path& out);

/// Reads OUT/<estimator>/trajectory.csv (and contacts.csv when present) and evaluates it.
/// The result also carries "dataset" (the folder) and "run" (OUT).
nlohmann::json evaluateEstimatorFolder(const data::Dataset& dataset, const std::filesystem::path& out,
                                       const std::string& estimator, const EvalOptions& options = {});

/// Every OUT/<estimator>/metrics.json of a run folder; InputError(kIo) when one is missing.
std::vector<ComparisonEntry> loadRunMetrics(const std::filesystem::path& out);

}  // namespace proprio::eval
