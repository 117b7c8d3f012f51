#include "proprio/sweep/study.hpp"

#include <glob.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <map>
#include <set>
#include <sstream>

#include "proprio/core/error.hpp"
#include "proprio/core/yaml_util.hpp"
#include "proprio/sweep/hash.hpp"

namespace fs = std::filesystem;

namespace proprio::sweep {

namespace {

using proprio::yaml::errorAt;

std::string shortest(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

bool parseDouble(const std::string& s, double& out) {
  if (s.empty()) return false;
  const char* b = s.c_str();
  char* e = nullptr;
  out = std::strtod(b, &e);
  return e == b + s.size();
}

bool parseBool(const std::string& s, bool& out) {
  if (s == "true" || s == "True" || s == "TRUE") return out = true, true;
  if (s == "false" || s == "False" || s == "FALSE") return out = false, true;
  return false;
}

enum class Kind { kNumber, kBool, kString };

Kind kindOf(const YAML::Node& scalar) {
  double d;
  bool b;
  if (parseBool(scalar.Scalar(), b)) return Kind::kBool;
  if (parseDouble(scalar.Scalar(), d)) return Kind::kNumber;
  return Kind::kString;
}

const char* kindName(Kind k) { return k == Kind::kNumber ? "a number" : k == Kind::kBool ? "true or false" : "a string"; }

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

/// The defaults' node at the dotted path, or an undefined node (the tree is not modified).
YAML::Node findLeaf(const YAML::Node& section, const std::vector<std::string>& path) {
  YAML::Node n;
  n.reset(section);
  for (const auto& p : path) {
    if (!n.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node& cn = n;
    const YAML::Node c = cn[p];
    if (!c.IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
    n.reset(c);
  }
  return n;
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

/// The canonical text of one scalar of kind `k` (checked by the caller).
std::string canonicalScalar(const YAML::Node& v, Kind k) {
  if (k == Kind::kNumber) {
    double d = 0.0;
    parseDouble(v.Scalar(), d);
    return shortest(d);
  }
  if (k == Kind::kBool) {
    bool b = false;
    parseBool(v.Scalar(), b);
    return b ? "true" : "false";
  }
  return quoted(v.Scalar());
}

/// Checks `value` against the default `def` and returns its canonical text.
std::string canonicalValue(const YAML::Node& value, const YAML::Node& def, const std::string& key, const std::string& file) {
  if (def.IsScalar()) {
    const Kind want = kindOf(def);
    if (!value.IsScalar()) throw errorAt(value, file, ErrorKind::kBadValue, "'" + key + "': expected " + kindName(want));
    const Kind got = kindOf(value);
    if (want != Kind::kString && got != want)
      throw errorAt(value, file, ErrorKind::kBadValue,
                    "'" + key + "': expected " + kindName(want) + " (the default is " + def.Scalar() + "), got '" +
                        value.Scalar() + "'");
    if (got == Kind::kNumber) {
      double d = 0.0;
      parseDouble(value.Scalar(), d);
      if (!std::isfinite(d)) throw errorAt(value, file, ErrorKind::kNonFinite, "'" + key + "' must be finite");
    }
    return canonicalScalar(value, want);
  }
  if (def.IsSequence()) {
    if (!value.IsSequence() || value.size() != def.size())
      throw errorAt(value, file, ErrorKind::kBadValue,
                    "'" + key + "': expected a list of " + std::to_string(def.size()) + " values, like the default");
    std::string out = "[";
    for (std::size_t i = 0; i < def.size(); ++i) {
      if (!def[i].IsScalar()) throw errorAt(value, file, ErrorKind::kBadValue, "'" + key + "': cannot be overridden");
      out += (i ? ", " : "") + canonicalValue(value[i], def[i], key, file);
    }
    return out + "]";
  }
  throw errorAt(value, file, ErrorKind::kBadValue, "'" + key + "' is a section, not an option");
}

struct Tree {
  std::map<std::string, Tree> children;
  std::string value;
};

void emit(const Tree& t, int indent, std::string& out) {
  for (const auto& [k, c] : t.children) {
    out += std::string(static_cast<std::size_t>(indent), ' ') + k + ":";
    if (c.children.empty()) {
      out += " " + c.value + "\n";
    } else {
      out += "\n";
      emit(c, indent + 2, out);
    }
  }
}

bool validPathStep(const std::string& s) {
  if (s.empty()) return false;
  return std::all_of(s.begin(), s.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'; });
}

class SpecReader {
 public:
  SpecReader(const fs::path& file, const StudyContext& ctx) : file_(file.string()), ctx_(ctx) {
    spec_.file = file;
    base_ = fs::absolute(file).parent_path();
  }

  StudySpec read() {
    const YAML::Node root = proprio::yaml::loadFile(file_);
    if (!root.IsMap()) throw errorAt(root, file_, ErrorKind::kBadValue, "expected a map (name:, datasets:, estimators:, ...)");
    proprio::yaml::rejectUnknownKeys(root, {"name", "datasets", "estimators", "grid", "list", "metrics", "pareto", "version"},
                                     file_, "the study");
    spec_.name = root["name"] ? proprio::yaml::as<std::string>(root["name"], file_, "name", "a string")
                              : fs::path(file_).stem().string();
    if (root["version"]) {
      spec_.version_mode = proprio::yaml::as<std::string>(root["version"], file_, "version", "binary or release");
      if (spec_.version_mode != "binary" && spec_.version_mode != "release")
        throw errorAt(root["version"], file_, ErrorKind::kBadValue, "'version': expected binary or release");
    }
    readEstimators(proprio::yaml::require(root, "estimators", file_));
    readDatasets(proprio::yaml::require(root, "datasets", file_));
    readConfigurations(root["grid"], root["list"]);
    readMetrics(proprio::yaml::require(root, "metrics", file_));
    if (root["pareto"]) readPareto(root["pareto"]);
    return spec_;
  }

 private:
  void readEstimators(const YAML::Node& n) {
    if (!n.IsSequence() || n.size() == 0)
      throw errorAt(n, file_, ErrorKind::kBadValue, "'estimators': expected a non-empty list of estimator names");
    std::string names;
    for (const auto& kv : ctx_.defaults) names += (names.empty() ? "" : ", ") + kv.first.Scalar();
    for (const auto& e : n) {
      const std::string name = proprio::yaml::as<std::string>(e, file_, "estimators", "an estimator name");
      if (!ctx_.defaults[name].IsDefined())
        throw errorAt(e, file_, ErrorKind::kBadValue, "unknown estimator '" + name + "' (registered: " + names + ")");
      if (std::find(spec_.estimators.begin(), spec_.estimators.end(), name) != spec_.estimators.end())
        throw errorAt(e, file_, ErrorKind::kBadValue, "estimator '" + name + "' listed twice");
      spec_.estimators.push_back(name);
    }
  }

  void addDataset(DatasetEntry d, const YAML::Node& at) {
    for (const auto& o : spec_.datasets)
      if (o.name == d.name) throw errorAt(at, file_, ErrorKind::kBadValue, "dataset '" + d.name + "' appears twice");
    spec_.datasets.push_back(std::move(d));
  }

  void readDatasets(const YAML::Node& n) {
    if (!n.IsSequence() || n.size() == 0)
      throw errorAt(n, file_, ErrorKind::kBadValue, "'datasets': expected a non-empty list of {name, path | glob | simulate}");
    for (const auto& d : n) {
      if (!d.IsMap()) throw errorAt(d, file_, ErrorKind::kBadValue, "a dataset: expected a map {name, path | glob | simulate}");
      proprio::yaml::rejectUnknownKeys(d, {"name", "path", "glob", "simulate"}, file_, "a dataset");
      const std::string group = proprio::yaml::as<std::string>(proprio::yaml::require(d, "name", file_), file_, "name", "a string");
      const int kinds = (d["path"] ? 1 : 0) + (d["glob"] ? 1 : 0) + (d["simulate"] ? 1 : 0);
      if (kinds != 1)
        throw errorAt(d, file_, ErrorKind::kBadValue, "dataset '" + group + "': expected exactly one of path, glob, simulate");
      if (d["path"]) {
        const YAML::Node p = d["path"];
        fs::path path = proprio::yaml::as<std::string>(p, file_, "path", "a folder");
        if (path.is_relative()) path = base_ / path;
        if (!fs::is_directory(path))
          throw errorAt(p, file_, ErrorKind::kIo, "dataset '" + group + "': no such folder " + path.lexically_normal().string());
        addDataset(DatasetEntry{group, group, path.lexically_normal(), std::nullopt}, d);
      } else if (d["glob"]) {
        const YAML::Node g = d["glob"];
        std::string pattern = proprio::yaml::as<std::string>(g, file_, "glob", "a glob pattern");
        if (!fs::path(pattern).is_absolute()) pattern = (base_ / pattern).string();
        glob_t gl{};
        const int rc = ::glob(pattern.c_str(), GLOB_ONLYDIR | GLOB_MARK, nullptr, &gl);
        std::vector<fs::path> found;
        if (rc == 0)
          for (std::size_t i = 0; i < gl.gl_pathc; ++i) {
            fs::path p = fs::path(gl.gl_pathv[i]);
            if (fs::is_directory(p)) found.push_back(fs::path(p.string().substr(0, p.string().find_last_not_of('/') + 1)));
          }
        ::globfree(&gl);
        if (found.empty()) throw errorAt(g, file_, ErrorKind::kIo, "dataset '" + group + "': no folder matches " + pattern);
        std::sort(found.begin(), found.end());
        for (const auto& p : found) addDataset(DatasetEntry{group, group + "/" + p.filename().string(), p.lexically_normal(), std::nullopt}, g);
      } else {
        readSimulated(group, d["simulate"]);
      }
    }
  }

  void readSimulated(const std::string& group, const YAML::Node& s) {
    if (!s.IsMap()) throw errorAt(s, file_, ErrorKind::kBadValue, "'simulate': expected a map {scenario, engine, duration_s, seeds, imu}");
    proprio::yaml::rejectUnknownKeys(s, {"scenario", "engine", "duration_s", "seed", "seeds", "imu"}, file_, "simulate");
    SimulatedDataset sim;
    const YAML::Node sc = proprio::yaml::require(s, "scenario", file_);
    sim.scenario = proprio::yaml::as<std::string>(sc, file_, "scenario", "a scenario name");
    if (!ctx_.scenarios.empty() && std::find(ctx_.scenarios.begin(), ctx_.scenarios.end(), sim.scenario) == ctx_.scenarios.end()) {
      std::string names;
      for (const auto& x : ctx_.scenarios) names += (names.empty() ? "" : ", ") + x;
      throw errorAt(sc, file_, ErrorKind::kBadValue, "unknown scenario '" + sim.scenario + "' (expected one of: " + names + ")");
    }
    if (s["engine"]) {
      sim.engine = proprio::yaml::as<std::string>(s["engine"], file_, "engine", "home or mujoco");
      if (sim.engine != "home" && sim.engine != "mujoco")
        throw errorAt(s["engine"], file_, ErrorKind::kBadValue, "'engine': expected home or mujoco");
    }
    if (s["imu"]) {
      sim.imu = proprio::yaml::as<std::string>(s["imu"], file_, "imu", "kvh1775 or gx5");
      if (sim.imu != "kvh1775" && sim.imu != "gx5") throw errorAt(s["imu"], file_, ErrorKind::kBadValue, "'imu': expected kvh1775 or gx5");
    }
    if (s["duration_s"]) {
      sim.duration_s = proprio::yaml::asFiniteDouble(s["duration_s"], file_, "duration_s");
      if (sim.duration_s <= 0.0) throw errorAt(s["duration_s"], file_, ErrorKind::kBadValue, "'duration_s': expected > 0 [s]");
    }
    if (s["seed"] && s["seeds"]) throw errorAt(s, file_, ErrorKind::kBadValue, "give seed or seeds, not both");
    std::vector<std::uint64_t> seeds{1};
    if (s["seed"]) seeds = {proprio::yaml::as<std::uint64_t>(s["seed"], file_, "seed", "a non-negative integer")};
    if (s["seeds"]) {
      const YAML::Node l = s["seeds"];
      if (!l.IsSequence() || l.size() == 0) throw errorAt(l, file_, ErrorKind::kBadValue, "'seeds': expected a non-empty list of integers");
      seeds.clear();
      for (const auto& x : l) seeds.push_back(proprio::yaml::as<std::uint64_t>(x, file_, "seeds", "a non-negative integer"));
    }
    for (const std::uint64_t seed : seeds) {
      sim.seed = seed;
      const std::string name = seeds.size() == 1 && !s["seeds"] ? group : group + "/seed" + std::to_string(seed);
      addDataset(DatasetEntry{group, name, ctx_.cache_dir / sim.folderName(ctx_.version), sim}, s);
    }
  }

  /// Resolves a key to the estimators it applies to; throws at `at` when it names nothing.
  std::vector<std::string> resolveKey(const std::string& key, const YAML::Node& at, std::vector<YAML::Node>& defs) {
    const std::vector<std::string> parts = split(key, '.');
    if (parts.size() < 2 || std::any_of(parts.begin(), parts.end(), [](const std::string& p) { return p.empty(); }))
      throw errorAt(at, file_, ErrorKind::kBadValue,
                    "option key '" + key + "': expected <estimator>.<option path> or *.<option path> (see `proprio config --print-defaults`)");
    const std::vector<std::string> path(parts.begin() + 1, parts.end());
    std::vector<std::string> out;
    defs.clear();
    const auto candidates = parts[0] == "*" ? spec_.estimators : std::vector<std::string>{parts[0]};
    for (const auto& e : candidates) {
      if (!ctx_.defaults[e].IsDefined())
        throw errorAt(at, file_, ErrorKind::kBadValue, "option key '" + key + "': unknown estimator '" + e + "'");
      if (std::find(spec_.estimators.begin(), spec_.estimators.end(), e) == spec_.estimators.end())
        throw errorAt(at, file_, ErrorKind::kBadValue, "option key '" + key + "': the study does not run '" + e + "' (estimators:)");
      const YAML::Node leaf = findLeaf(ctx_.defaults[e], path);
      if (!leaf.IsDefined()) {
        if (parts[0] == "*") continue;
        throw errorAt(at, file_, ErrorKind::kBadValue,
                      "unknown option '" + key + "': '" + e + "' has no option " + key.substr(parts[0].size() + 1) +
                          " (see `proprio config --print-defaults`)");
      }
      if (leaf.IsMap()) throw errorAt(at, file_, ErrorKind::kBadValue, "'" + key + "' is a section, not an option");
      out.push_back(e);
      defs.push_back(leaf);
    }
    if (out.empty())
      throw errorAt(at, file_, ErrorKind::kBadValue, "unknown option '" + key + "': no estimator of the study has it (see `proprio config --print-defaults`)");
    return out;
  }

  /// The override of `key` = `value`, checked against every estimator it applies to.
  Override makeOverride(const std::string& key, const YAML::Node& key_node, const YAML::Node& value) {
    std::vector<YAML::Node> defs;
    Override o;
    o.key = key;
    o.applies_to = resolveKey(key, key_node, defs);
    for (std::size_t i = 0; i < defs.size(); ++i) {
      const std::string v = canonicalValue(value, defs[i], key, file_);
      if (i == 0) o.value = v;
      else if (v != o.value)
        throw errorAt(value, file_, ErrorKind::kBadValue, "'" + key + "': the estimators' defaults differ in kind");
    }
    if (std::find(spec_.parameters.begin(), spec_.parameters.end(), key) == spec_.parameters.end()) {
      // Two keys must not set the same option of the same estimator.
      for (const auto& [other, applies] : applies_)
        for (const auto& e : applies)
          if (std::find(o.applies_to.begin(), o.applies_to.end(), e) != o.applies_to.end() &&
              split(other, '.').size() == split(key, '.').size() &&
              other.substr(other.find('.')) == key.substr(key.find('.')))
            throw errorAt(key_node, file_, ErrorKind::kBadValue,
                          "'" + key + "' sets the option '" + other + "' sets for '" + e + "'");
      spec_.parameters.push_back(key);
      applies_[key] = o.applies_to;
    }
    return o;
  }

  void readConfigurations(const YAML::Node& grid, const YAML::Node& list) {
    std::vector<std::vector<Override>> base{{}};
    if (list) {
      if (!list.IsSequence() || list.size() == 0)
        throw errorAt(list, file_, ErrorKind::kBadValue, "'list': expected a non-empty list of maps {option key: value}");
      base.clear();
      for (const auto& entry : list) {
        if (!entry.IsMap()) throw errorAt(entry, file_, ErrorKind::kBadValue, "a 'list' entry: expected a map {option key: value}");
        std::vector<Override> c;
        for (const auto& kv : entry) c.push_back(makeOverride(kv.first.Scalar(), kv.first, kv.second));
        base.push_back(std::move(c));
      }
    }
    if (grid) {
      if (!grid.IsMap()) throw errorAt(grid, file_, ErrorKind::kBadValue, "'grid': expected a map {option key: [values]}");
      for (const auto& kv : grid) {
        const std::string key = kv.first.Scalar();
        if (!kv.second.IsSequence() || kv.second.size() == 0)
          throw errorAt(kv.second, file_, ErrorKind::kBadValue, "'" + key + "': expected a non-empty list of values");
        std::vector<Override> values;
        for (const auto& v : kv.second) values.push_back(makeOverride(key, kv.first, v));
        for (const auto& c : base)
          for (const auto& o : c)
            if (o.key == key) throw errorAt(kv.first, file_, ErrorKind::kBadValue, "'" + key + "' is in both grid and list");
        std::vector<std::vector<Override>> next;
        for (const auto& c : base)
          for (const auto& v : values) {
            auto n = c;
            n.push_back(v);
            next.push_back(std::move(n));
          }
        base = std::move(next);
      }
    }
    for (auto& c : base) {
      Configuration conf;
      for (const auto& p : spec_.parameters)
        for (const auto& o : c)
          if (o.key == p) conf.overrides.push_back(o);
      spec_.configurations.push_back(std::move(conf));
    }
  }

  void readMetrics(const YAML::Node& n) {
    if (!(n.IsMap() || n.IsSequence()) || n.size() == 0)
      throw errorAt(n, file_, ErrorKind::kBadValue, "'metrics': expected a map {name: path} or a list of paths");
    const auto add = [&](const std::string& name, const YAML::Node& pnode) {
      Metric m;
      m.name = name;
      m.path = proprio::yaml::as<std::string>(pnode, file_, "metrics", "a path like overall.ate_m");
      std::string rest = m.path;
      if (rest.rfind("run.", 0) == 0) {
        m.from_run_json = true;
        rest = rest.substr(4);
      }
      for (const std::string& step : split(rest, '.')) {
        std::string key = step;
        long index = -1;
        const auto br = step.find('[');
        if (br != std::string::npos) {
          key = step.substr(0, br);
          const std::string idx = step.substr(br + 1);
          if (idx.size() < 2 || idx.back() != ']' ||
              !std::all_of(idx.begin(), idx.end() - 1, [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }))
            throw errorAt(pnode, file_, ErrorKind::kBadValue, "metric '" + name + "': bad index in '" + m.path + "' (expected key[N])");
          index = std::stol(idx.substr(0, idx.size() - 1));
        }
        if (!validPathStep(key))
          throw errorAt(pnode, file_, ErrorKind::kBadValue,
                        "metric '" + name + "': bad path '" + m.path + "' (expected keys joined by '.', e.g. overall.final_drift_m[2])");
        m.steps.emplace_back(key, -1);
        if (index >= 0) m.steps.emplace_back("", index);
      }
      for (const auto& o : spec_.metrics)
        if (o.name == name) throw errorAt(pnode, file_, ErrorKind::kBadValue, "metric '" + name + "' appears twice");
      if (!validPathStep(name)) throw errorAt(pnode, file_, ErrorKind::kBadValue, "metric name '" + name + "': use letters, digits, _ and -");
      spec_.metrics.push_back(std::move(m));
    };
    if (n.IsMap())
      for (const auto& kv : n) add(kv.first.Scalar(), kv.second);
    else
      for (const auto& p : n) {
        std::string name = proprio::yaml::as<std::string>(p, file_, "metrics", "a path");
        std::replace(name.begin(), name.end(), '.', '_');
        std::replace(name.begin(), name.end(), '[', '_');
        name.erase(std::remove(name.begin(), name.end(), ']'), name.end());
        add(name, p);
      }
  }

  void readPareto(const YAML::Node& n) {
    if (!n.IsSequence() || n.size() != 2) throw errorAt(n, file_, ErrorKind::kBadValue, "'pareto': expected two metric names");
    std::string ab[2];
    for (std::size_t i = 0; i < 2; ++i) {
      ab[i] = proprio::yaml::as<std::string>(n[i], file_, "pareto", "a metric name");
      if (std::none_of(spec_.metrics.begin(), spec_.metrics.end(), [&](const Metric& m) { return m.name == ab[i]; }))
        throw errorAt(n[i], file_, ErrorKind::kBadValue, "'pareto': '" + ab[i] + "' is not one of the study's metrics");
    }
    spec_.pareto = std::make_pair(ab[0], ab[1]);
  }

  std::string file_;
  const StudyContext& ctx_;
  fs::path base_;
  StudySpec spec_;
  std::map<std::string, std::vector<std::string>> applies_;
};

}  // namespace

std::vector<std::string> SimulatedDataset::arguments() const {
  return {"simulate", "--engine", engine, "--scenario", scenario, "--duration", shortest(duration_s), "--seed",
          std::to_string(seed), "--imu", imu};
}

std::string SimulatedDataset::folderName(const std::string& version) const {
  Fnv1a64 h;
  h.update("proprio-sweep-sim 1\n" + version + "\n");
  for (const auto& a : arguments()) h.update(a + "\n");
  return scenario + "_" + engine + "_seed" + std::to_string(seed) + "_" + hex64(h.value());
}

std::string Override::leaf() const { return key.substr(key.find('.') + 1); }

std::string Configuration::label() const {
  if (overrides.empty()) return "defaults";
  std::string out;
  for (const auto& o : overrides) out += (out.empty() ? "" : ", ") + o.key + "=" + o.value;
  return out;
}

std::string configYaml(const Configuration& c, const std::string& estimator) {
  Tree root;
  for (const auto& o : c.overrides) {
    if (std::find(o.applies_to.begin(), o.applies_to.end(), estimator) == o.applies_to.end()) continue;
    Tree* t = &root.children[estimator];
    for (const auto& p : split(o.leaf(), '.')) t = &t->children[p];
    t->value = o.value;
  }
  std::string out;
  emit(root, 0, out);
  return out;
}

std::optional<double> extractMetric(const Metric& metric, const nlohmann::json& metrics, const nlohmann::json& run_entry) {
  const nlohmann::json* j = metric.from_run_json ? &run_entry : &metrics;
  for (const auto& [key, index] : metric.steps) {
    if (index >= 0) {
      if (!j->is_array() || static_cast<std::size_t>(index) >= j->size()) return std::nullopt;
      j = &(*j)[static_cast<std::size_t>(index)];
    } else {
      if (!j->is_object()) return std::nullopt;
      const auto it = j->find(key);
      if (it == j->end()) return std::nullopt;
      j = &*it;
    }
  }
  if (j->is_boolean()) return j->get<bool>() ? 1.0 : 0.0;
  if (!j->is_number()) return std::nullopt;
  const double v = j->get<double>();
  if (!std::isfinite(v)) return std::nullopt;
  return v;
}

StudySpec loadStudy(const fs::path& file, const StudyContext& context) { return SpecReader(file, context).read(); }

std::string runHash(const std::string& dataset_hash, const std::string& estimator, const std::string& config_yaml,
                    const std::string& version) {
  Fnv1a64 h;
  h.update("proprio-sweep-run 1\n" + dataset_hash + "\n" + estimator + "\n" + version + "\n" + config_yaml);
  return hex64(h.value());
}

std::vector<PlannedRun> planRuns(const StudySpec& spec, const std::vector<std::string>& dataset_hashes,
                                 const std::string& version) {
  std::vector<PlannedRun> out;
  for (std::size_t d = 0; d < spec.datasets.size(); ++d)
    for (std::size_t c = 0; c < spec.configurations.size(); ++c)
      for (const auto& e : spec.estimators) {
        PlannedRun r;
        r.dataset = d;
        r.configuration = c;
        r.estimator = e;
        r.config_yaml = configYaml(spec.configurations[c], e);
        r.dataset_hash = dataset_hashes.at(d);
        r.hash = runHash(r.dataset_hash, e, r.config_yaml, version);
        out.push_back(std::move(r));
      }
  return out;
}

}  // namespace proprio::sweep
