// Tables of metrics: the printed table of one run, and the estimator x terrain x metric
// comparison written by `proprio compare` as Markdown and CSV (docs/evaluation.md, "Comparison").
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace proprio::eval {

/// One scalar of a metric set: `key` in the JSON, `component` the array element (-1 for a
/// scalar), `name` the flattened column name (e.g. "final_drift_m_z").
struct MetricField {
  std::string key;
  int component = -1;
  std::string name;
};

/// The scalar fields of a metric set in table order: the documented metrics first, then any
/// other numeric key alphabetically. Arrays of 3 become _x/_y/_z, roll_pitch_rmse_deg becomes
/// _roll/_pitch; nested objects (contact_per_foot) and counts of samples are left out.
std::vector<MetricField> metricFields(const nlohmann::json& metric_set);

/// The value of a field, or NaN when null or absent.
double fieldValue(const nlohmann::json& metric_set, const MetricField& field);

/// Printed table of one metrics.json: one row per metric, one column for "overall" and one per
/// segment ("label [t_begin, t_end)"). Nulls print as "-".
std::string formatMetricsTable(const nlohmann::json& metrics);

/// One estimator's metrics.json, from the run folder `run` (used to tell runs apart).
struct ComparisonEntry {
  std::string estimator;
  std::string run;
  nlohmann::json metrics;
};

/// estimator x terrain x metric: one column per (estimator, terrain) with terrain "all" (the
/// "overall" set) and every label of "terrains"; "all" is left out when a run has one terrain
/// label covering every sample (it would repeat that column). An estimator name that occurs in
/// more than one run is written "name [run]".
struct ComparisonTable {
  struct Column {
    std::string estimator;
    std::string terrain;
  };
  std::vector<Column> columns;
  std::vector<MetricField> fields;
  std::vector<std::vector<double>> values;  ///< values[column][field], NaN = not applicable
};

ComparisonTable buildComparison(const std::vector<ComparisonEntry>& entries);
/// Markdown: one row per metric, one column per (estimator, terrain); "-" for not applicable.
std::string comparisonMarkdown(const ComparisonTable& table);
/// CSV (docs/conventions.md): header `estimator,terrain,<field names...>`, one row per
/// (estimator, terrain); an empty field for not applicable.
std::string comparisonCsv(const ComparisonTable& table);

}  // namespace proprio::eval
