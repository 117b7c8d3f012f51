// One configuration layer for every options struct in proprio: an options struct describes its
// keys once (a tree of sections and fields, each with a unit and a meaning), and the same
// description reads YAML over the defaults, prints the documented defaults and lists the keys.
//
//   std::vector<OptionEntry> schema(MyOptions& o) {
//     return {field("rate_hz", &o.rate_hz, "[Hz] keyframes per second"),
//             section("solver", "Ceres", {field("max_iterations", &o.solver.max_iterations, "[-] per solve")})};
//   }
//
// Reading: absent keys keep their values; an unknown key, a value of the wrong type or a
// non-finite number is an InputError with the file, line and column of the node. Writing: one
// `key: value  # doc` line per field, sections nested; numbers in their shortest round-trip form,
// so that reading the text back gives the same options bit for bit. Validation is the options
// struct's own validate(), called by the caller after reading.
#pragma once

#include <yaml-cpp/yaml.h>

#include <functional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "proprio/core/so3.hpp"

namespace proprio::config {

/// A field whose value is one of a set of names (an enum).
struct NamedChoice {
  std::vector<std::string> names;
  std::function<std::string()> get;
  std::function<bool(const std::string&)> set;  ///< false for a name not in `names`
};

/// std::vector<double>*: a YAML list of finite numbers (any length, the owner's validate() checks it).
using OptionTarget = std::variant<std::monostate, double*, int*, bool*, Vec3*, std::vector<double>*, std::string*, NamedChoice>;

struct OptionEntry {
  std::string key;
  std::string doc;  ///< "[unit] meaning"
  OptionTarget target;
  std::vector<OptionEntry> children;  ///< a section when not empty
};

template <typename T>
OptionEntry field(std::string key, T* target, std::string doc) {
  return OptionEntry{std::move(key), std::move(doc), OptionTarget{target}, {}};
}

/// An enum field: `names` maps each spelling to its value.
template <typename E>
OptionEntry choice(std::string key, E* target, std::vector<std::pair<std::string, E>> names, std::string doc) {
  NamedChoice c;
  for (const auto& n : names) c.names.push_back(n.first);
  c.get = [target, names] {
    for (const auto& n : names)
      if (n.second == *target) return n.first;
    return std::string("?");
  };
  c.set = [target, names](const std::string& s) {
    for (const auto& n : names)
      if (n.first == s) {
        *target = n.second;
        return true;
      }
    return false;
  };
  return OptionEntry{std::move(key), std::move(doc), OptionTarget{std::move(c)}, {}};
}

OptionEntry section(std::string key, std::string doc, std::vector<OptionEntry> children);

/// Reads `node` (a map, or undefined/null for no change) into the schema's targets. `path` names
/// the enclosing section in messages (e.g. "smoother").
void readOptions(const std::vector<OptionEntry>& schema, const YAML::Node& node, const std::string& file,
                 const std::string& path);

/// The documented YAML of the schema's current values, indented by `indent` spaces.
std::string writeOptions(const std::vector<OptionEntry>& schema, int indent = 0);

/// Every field's dotted key path, e.g. "solver.max_iterations".
std::vector<std::string> optionKeys(const std::vector<OptionEntry>& schema);

}  // namespace proprio::config
