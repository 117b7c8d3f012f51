// The results of a study (docs/sweep.md, "Results"): one table run x metric with the overrides
// as columns, and a summary per configuration (median and spread over the logs of a dataset
// group), each as CSV and Markdown, plus study.json for the figure script.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "proprio/sweep/study.hpp"

namespace proprio::sweep {

enum class RunStatus { kOk, kFailed, kMissing };

struct ResultRow {
  std::size_t planned = 0;  ///< index into the plan
  RunStatus status = RunStatus::kMissing;
  std::vector<std::optional<double>> values;  ///< one per StudySpec::metrics
};

/// Reads the metrics of every planned row from the study folder (each run's files once).
std::vector<ResultRow> collectResults(const StudySpec& spec, const std::vector<PlannedRun>& plan,
                                      const std::filesystem::path& study);

/// A number in shortest round-trip form ("" when absent).
std::string formatNumber(const std::optional<double>& v);

struct SummaryRow {
  std::string group, estimator;
  std::vector<std::string> parameters;  ///< per StudySpec::parameters: the value, "" when it does not apply
  std::size_t logs = 0, failed = 0;
  struct Stat {
    std::optional<double> median, min, max;
  };
  std::vector<Stat> stats;  ///< per metric, over the group's logs
};

/// Rows grouped by (dataset group, estimator, the overrides that apply to the estimator).
std::vector<SummaryRow> summarize(const StudySpec& spec, const std::vector<PlannedRun>& plan,
                                  const std::vector<ResultRow>& rows);

/// Writes table.csv, table.md, summary.csv, summary.md and study.json into `study` (atomically).
void writeResults(const StudySpec& spec, const std::vector<PlannedRun>& plan, const std::vector<ResultRow>& rows,
                  const std::filesystem::path& study);

}  // namespace proprio::sweep
