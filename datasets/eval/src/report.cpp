#include "proprio/eval/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>

#include "proprio/datasets/csv.hpp"

namespace proprio::eval {

using nlohmann::json;

namespace {

/// Documented order of the metrics (docs/evaluation.md).
const std::vector<std::string>& preferredOrder() {
  static const std::vector<std::string> keys{
      "ate_m", "ate_se3_m", "ate_sim3_m", "final_drift_m", "max_drift_m", "xy_drift_m", "drift_norm_m", "distance_m",
      "drift_pct_distance", "z_drift_rate_m_per_min", "vel_rmse_mps", "roll_pitch_rmse_deg", "final_yaw_drift_deg",
      "yaw_drift_deg_per_min", "rpe_1s_m", "rpe_1s_deg", "rpe_10s_m", "rpe_10s_deg", "rpe_1m_m", "rpe_1m_deg",
      "rpe_1m_pct", "rpe_5m_m", "rpe_5m_deg", "rpe_5m_pct", "nees_p_mean", "nees_p_above_chi2_95", "nees_v_mean",
      "nees_v_above_chi2_95", "contact_precision", "contact_recall", "contact_accuracy", "touchdown_latency_ms",
      "touchdown_latency_std_ms", "liftoff_latency_ms", "liftoff_latency_std_ms", "toggles_per_stance",
      "chatter_per_stance", "stances", "touchdowns_missed", "liftoffs_missed", "duration_s"};
  return keys;
}

const std::set<std::string>& leftOut() {
  static const std::set<std::string> keys{"samples", "label", "t_begin", "t_end", "contact_per_foot"};
  return keys;
}

void addFields(std::vector<MetricField>& out, const std::string& key, const json& v) {
  if (v.is_array()) {
    static const char* xyz[] = {"x", "y", "z"};
    static const char* rp[] = {"roll", "pitch"};
    const bool is_rp = key == "roll_pitch_rmse_deg";
    for (std::size_t c = 0; c < v.size() && c < 3; ++c)
      out.push_back({key, static_cast<int>(c), key + "_" + (is_rp ? rp[c < 2 ? c : 1] : xyz[c])});
  } else {
    out.push_back({key, -1, key});
  }
}

std::string fmt(double v) {
  if (!std::isfinite(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

std::string pad(const std::string& s, std::size_t w, bool right) {
  if (s.size() >= w) return s;
  return right ? std::string(w - s.size(), ' ') + s : s + std::string(w - s.size(), ' ');
}

/// Text table with aligned columns: first column left, the others right.
std::string alignedTable(const std::vector<std::vector<std::string>>& rows) {
  std::vector<std::size_t> w;
  for (const auto& r : rows)
    for (std::size_t c = 0; c < r.size(); ++c) {
      if (w.size() <= c) w.push_back(0);
      w[c] = std::max(w[c], r[c].size());
    }
  std::string out;
  for (const auto& r : rows) {
    for (std::size_t c = 0; c < r.size(); ++c) {
      if (c) out += "  ";
      out += pad(r[c], w[c], c > 0);
    }
    out += "\n";
  }
  return out;
}

}  // namespace

std::vector<MetricField> metricFields(const json& set) {
  std::vector<MetricField> out;
  if (!set.is_object()) return out;
  for (const auto& k : preferredOrder())
    if (set.contains(k)) addFields(out, k, set[k]);
  std::vector<std::string> rest;
  for (auto it = set.begin(); it != set.end(); ++it) {
    const auto& k = it.key();
    if (leftOut().count(k) || std::find(preferredOrder().begin(), preferredOrder().end(), k) != preferredOrder().end()) continue;
    if (it->is_number() || it->is_null() || (it->is_array() && !it->empty() && ((*it)[0].is_number() || (*it)[0].is_null())))
      rest.push_back(k);
  }
  std::sort(rest.begin(), rest.end());
  for (const auto& k : rest) addFields(out, k, set[k]);
  return out;
}

double fieldValue(const json& set, const MetricField& f) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  if (!set.is_object() || !set.contains(f.key)) return nan;
  const json& v = set[f.key];
  if (f.component < 0) return v.is_number() ? v.get<double>() : nan;
  if (!v.is_array() || static_cast<std::size_t>(f.component) >= v.size()) return nan;
  const json& x = v[static_cast<std::size_t>(f.component)];
  return x.is_number() ? x.get<double>() : nan;
}

std::string formatMetricsTable(const json& metrics) {
  std::vector<const json*> sets{&metrics.at("overall")};
  std::vector<std::string> head{"metric", "overall"};
  if (metrics.contains("segments"))
    for (const auto& s : metrics["segments"]) {
      sets.push_back(&s);
      head.push_back(s.value("label", std::string("?")) + " [" + fmt(s.value("t_begin", 0.0)) + ", " +
                     fmt(s.value("t_end", 0.0)) + ")");
    }
  std::vector<std::vector<std::string>> rows{head};
  for (const auto& f : metricFields(metrics.at("overall"))) {
    std::vector<std::string> r{f.name};
    for (const json* s : sets) r.push_back(fmt(fieldValue(*s, f)));
    rows.push_back(r);
  }
  return alignedTable(rows);
}

ComparisonTable buildComparison(const std::vector<ComparisonEntry>& entries) {
  ComparisonTable t;
  std::map<std::string, std::set<std::string>> runs_of;
  for (const auto& e : entries) runs_of[e.estimator].insert(e.run);
  std::vector<const json*> sets;
  for (const auto& e : entries) {
    const std::string name = runs_of[e.estimator].size() > 1 ? e.estimator + " [" + e.run + "]" : e.estimator;
    // "all" repeats the terrain's column when the run has one terrain covering every sample.
    const json* terrains = e.metrics.contains("terrains") ? &e.metrics["terrains"] : nullptr;
    const bool single = terrains && terrains->size() == 1 && e.metrics.contains("overall") &&
                        terrains->begin()->value("samples", -1) == e.metrics["overall"].value("samples", -2);
    if (e.metrics.contains("overall") && !single) {
      t.columns.push_back({name, "all"});
      sets.push_back(&e.metrics["overall"]);
    }
    if (e.metrics.contains("terrains"))
      for (auto it = e.metrics["terrains"].begin(); it != e.metrics["terrains"].end(); ++it) {
        t.columns.push_back({name, it.key()});
        sets.push_back(&it.value());
      }
  }
  // Fields: the union over every set, in the order of the first set that has each.
  std::set<std::string> seen;
  for (const json* s : sets)
    for (const auto& f : metricFields(*s))
      if (seen.insert(f.name).second) t.fields.push_back(f);
  for (const json* s : sets) {
    std::vector<double> col;
    for (const auto& f : t.fields) col.push_back(fieldValue(*s, f));
    t.values.push_back(col);
  }
  return t;
}

std::string comparisonMarkdown(const ComparisonTable& t) {
  std::string out = "| metric |";
  for (const auto& c : t.columns) out += " " + c.estimator + " / " + c.terrain + " |";
  out += "\n|---|";
  for (std::size_t c = 0; c < t.columns.size(); ++c) out += "---:|";
  out += "\n";
  for (std::size_t f = 0; f < t.fields.size(); ++f) {
    out += "| " + t.fields[f].name + " |";
    for (std::size_t c = 0; c < t.columns.size(); ++c) out += " " + fmt(t.values[c][f]) + " |";
    out += "\n";
  }
  return out;
}

std::string comparisonCsv(const ComparisonTable& t) {
  std::string out = "estimator,terrain";
  for (const auto& f : t.fields) out += "," + f.name;
  out += "\n";
  for (std::size_t c = 0; c < t.columns.size(); ++c) {
    out += t.columns[c].estimator + "," + t.columns[c].terrain;
    for (std::size_t f = 0; f < t.fields.size(); ++f) {
      out += ",";
      if (std::isfinite(t.values[c][f])) data::appendShortest(out, t.values[c][f]);
    }
    out += "\n";
  }
  return out;
}

}  // namespace proprio::eval
