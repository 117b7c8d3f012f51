#include "proprio/sweep/results.hpp"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <unordered_map>

#include "proprio/core/atomic_output.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace proprio::sweep {

namespace {

const char* statusName(RunStatus s) { return s == RunStatus::kOk ? "ok" : s == RunStatus::kFailed ? "failed" : "missing"; }

bool applies(const Override& o, const std::string& estimator) {
  return std::find(o.applies_to.begin(), o.applies_to.end(), estimator) != o.applies_to.end();
}

/// One CSV field (RFC 4180): in double quotes, inner quotes doubled, when it holds a comma, a
/// quote or a line break (a dataset named "foam, 2 cm" or a list-valued override); else as is.
std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

/// A parameter's value for a row: the canonical text without quotes, "" when it does not apply.
std::string parameterValue(const Configuration& c, const std::string& key, const std::string& estimator) {
  for (const auto& o : c.overrides)
    if (o.key == key && applies(o, estimator)) {
      std::string v = o.value;
      if (v.size() >= 2 && v.front() == '"' && v.back() == '"') v = v.substr(1, v.size() - 2);
      return v;
    }
  return "";
}

std::optional<json> readJson(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return std::nullopt;
  try {
    return json::parse(in);
  } catch (const json::exception&) {
    return std::nullopt;
  }
}

std::optional<double> median(std::vector<double> v) {
  if (v.empty()) return std::nullopt;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string md(const std::string& s) { return s.empty() ? "-" : s; }

}  // namespace

std::string formatNumber(const std::optional<double>& v) {
  if (!v) return "";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, *v);
  return std::string(buf, r.ptr);
}

std::vector<ResultRow> collectResults(const StudySpec& spec, const std::vector<PlannedRun>& plan, const fs::path& study) {
  struct RunData {
    RunStatus status = RunStatus::kMissing;
    std::vector<std::optional<double>> values;
  };
  std::unordered_map<std::string, RunData> cache;
  std::vector<ResultRow> rows;
  rows.reserve(plan.size());
  for (std::size_t i = 0; i < plan.size(); ++i) {
    const PlannedRun& p = plan[i];
    auto it = cache.find(p.hash);
    if (it == cache.end()) {
      RunData d;
      d.values.assign(spec.metrics.size(), std::nullopt);
      const fs::path dir = study / "runs" / p.hash;
      std::error_code ec;
      if (fs::is_directory(dir, ec)) {
        d.status = RunStatus::kOk;
        const std::optional<json> run = readJson(dir / "out" / "run.json");
        const std::optional<json> metrics = readJson(dir / "out" / p.estimator / "metrics.json");
        const json none;
        const json& entry = run && run->contains("estimators") && (*run)["estimators"].contains(p.estimator)
                                ? (*run)["estimators"][p.estimator]
                                : none;
        for (std::size_t m = 0; m < spec.metrics.size(); ++m)
          d.values[m] = extractMetric(spec.metrics[m], metrics ? *metrics : none, entry);
      } else if (fs::exists(study / "failed" / (p.hash + ".log"), ec)) {
        d.status = RunStatus::kFailed;
      }
      it = cache.emplace(p.hash, std::move(d)).first;
    }
    rows.push_back(ResultRow{i, it->second.status, it->second.values});
  }
  return rows;
}

std::vector<SummaryRow> summarize(const StudySpec& spec, const std::vector<PlannedRun>& plan, const std::vector<ResultRow>& rows) {
  std::vector<SummaryRow> out;
  std::map<std::string, std::size_t> index;
  std::vector<std::vector<std::vector<double>>> values;  // [summary row][metric][log]
  std::vector<std::vector<std::string>> seen;            // run hashes already counted per summary row
  for (const ResultRow& r : rows) {
    const PlannedRun& p = plan[r.planned];
    const std::string& group = spec.datasets[p.dataset].group;
    std::vector<std::string> params;
    for (const auto& k : spec.parameters)
      params.push_back(parameterValue(spec.configurations[p.configuration], k, p.estimator));
    std::string key = group + "\n" + p.estimator;
    for (const auto& v : params) key += "\n" + v;
    auto it = index.find(key);
    if (it == index.end()) {
      SummaryRow s;
      s.group = group;
      s.estimator = p.estimator;
      s.parameters = params;
      it = index.emplace(key, out.size()).first;
      out.push_back(std::move(s));
      values.emplace_back(spec.metrics.size());
      seen.emplace_back();
    }
    auto& hashes = seen[it->second];
    if (std::find(hashes.begin(), hashes.end(), p.hash) != hashes.end()) continue;  // the same run again
    hashes.push_back(p.hash);
    SummaryRow& s = out[it->second];
    if (r.status != RunStatus::kOk) {
      ++s.failed;
      continue;
    }
    ++s.logs;
    for (std::size_t m = 0; m < spec.metrics.size(); ++m)
      if (r.values[m]) values[it->second][m].push_back(*r.values[m]);
  }
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i].stats.resize(spec.metrics.size());
    for (std::size_t m = 0; m < spec.metrics.size(); ++m) {
      const auto& v = values[i][m];
      if (v.empty()) continue;
      out[i].stats[m].median = median(v);
      out[i].stats[m].min = *std::min_element(v.begin(), v.end());
      out[i].stats[m].max = *std::max_element(v.begin(), v.end());
    }
  }
  return out;
}

void writeResults(const StudySpec& spec, const std::vector<PlannedRun>& plan, const std::vector<ResultRow>& rows,
                  const fs::path& study) {
  // table.csv / table.md
  std::string csv = "dataset,group,dataset_hash,estimator";
  std::string mdt = "| dataset | estimator |";
  for (const auto& k : spec.parameters) {
    csv += "," + csvField(k);
    mdt += " " + k + " |";
  }
  csv += ",run,status";
  mdt += " run | status |";
  for (const auto& m : spec.metrics) {
    csv += "," + csvField(m.name);
    mdt += " " + m.name + " |";
  }
  csv += "\n";
  mdt += "\n|";
  for (std::size_t i = 0; i < 4 + spec.parameters.size() + spec.metrics.size(); ++i) mdt += "---|";
  mdt += "\n";
  for (const ResultRow& r : rows) {
    const PlannedRun& p = plan[r.planned];
    const DatasetEntry& d = spec.datasets[p.dataset];
    csv += csvField(d.name) + "," + csvField(d.group) + "," + p.dataset_hash + "," + p.estimator;
    mdt += "| " + d.name + " | " + p.estimator + " |";
    for (const auto& k : spec.parameters) {
      const std::string v = parameterValue(spec.configurations[p.configuration], k, p.estimator);
      csv += "," + csvField(v);
      mdt += " " + md(v) + " |";
    }
    csv += "," + p.hash + "," + statusName(r.status);
    mdt += " " + p.hash + " | " + statusName(r.status) + " |";
    for (const auto& v : r.values) {
      csv += "," + formatNumber(v);
      char buf[64];
      if (v) std::snprintf(buf, sizeof buf, "%.4g", *v);
      mdt += " " + (v ? std::string(buf) : std::string("-")) + " |";
    }
    csv += "\n";
    mdt += "\n";
  }

  // summary.csv / summary.md
  const std::vector<SummaryRow> summary = summarize(spec, plan, rows);
  std::string scsv = "group,estimator";
  std::string smd = "| group | estimator |";
  for (const auto& k : spec.parameters) {
    scsv += "," + csvField(k);
    smd += " " + k + " |";
  }
  scsv += ",logs,failed";
  smd += " logs | failed |";
  for (const auto& m : spec.metrics) {
    scsv += "," + csvField(m.name + "_median") + "," + csvField(m.name + "_min") + "," + csvField(m.name + "_max");
    smd += " " + m.name + " median [min, max] |";
  }
  scsv += "\n";
  smd += "\n|";
  for (std::size_t i = 0; i < 4 + spec.parameters.size() + spec.metrics.size(); ++i) smd += "---|";
  smd += "\n";
  for (const SummaryRow& s : summary) {
    scsv += csvField(s.group) + "," + s.estimator;
    smd += "| " + s.group + " | " + s.estimator + " |";
    for (const auto& v : s.parameters) {
      scsv += "," + csvField(v);
      smd += " " + md(v) + " |";
    }
    scsv += "," + std::to_string(s.logs) + "," + std::to_string(s.failed);
    smd += " " + std::to_string(s.logs) + " | " + std::to_string(s.failed) + " |";
    for (const auto& st : s.stats) {
      scsv += "," + formatNumber(st.median) + "," + formatNumber(st.min) + "," + formatNumber(st.max);
      char buf[128];
      if (st.median) std::snprintf(buf, sizeof buf, "%.4g [%.4g, %.4g]", *st.median, *st.min, *st.max);
      smd += " " + (st.median ? std::string(buf) : std::string("-")) + " |";
    }
    scsv += "\n";
    smd += "\n";
  }

  json meta = {{"name", spec.name},
               {"spec", fs::absolute(spec.file).string()},
               {"parameters", spec.parameters},
               {"estimators", spec.estimators},
               {"metrics", json::array()},
               {"pareto", spec.pareto ? json::array({spec.pareto->first, spec.pareto->second}) : json(nullptr)},
               {"rows", rows.size()}};
  for (const auto& m : spec.metrics) meta["metrics"].push_back({{"name", m.name}, {"path", m.path}});
  std::size_t ok = 0, failed = 0, missing = 0;
  for (const auto& r : rows) (r.status == RunStatus::kOk ? ok : r.status == RunStatus::kFailed ? failed : missing)++;
  meta["rows_ok"] = ok;
  meta["rows_failed"] = failed;
  meta["rows_missing"] = missing;

  writeFileAtomic(study / "table.csv", csv);
  writeFileAtomic(study / "table.md", "# " + spec.name + ": every run\n\n" + mdt);
  writeFileAtomic(study / "summary.csv", scsv);
  writeFileAtomic(study / "summary.md",
                  "# " + spec.name + ": per configuration, median [min, max] over the logs of each group\n\n" + smd);
  writeFileAtomic(study / "study.json", meta.dump(2) + "\n");
}

}  // namespace proprio::sweep
