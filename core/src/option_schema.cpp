#include "proprio/core/option_schema.hpp"

#include <charconv>

#include "proprio/core/error.hpp"
#include "proprio/core/yaml_util.hpp"

namespace proprio::config {

namespace {

std::string keysOf(const std::vector<OptionEntry>& entries) {
  std::string s;
  for (const auto& e : entries) s += (s.empty() ? "" : ", ") + e.key;
  return s;
}

std::string joined(const std::vector<std::string>& names, const char* sep) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : sep) + n;
  return s;
}

// Shortest round-trip decimal form, so that reading the YAML back gives the same double.
std::string number(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

void readField(const OptionEntry& e, const YAML::Node& v, const std::string& file, const std::string& what) {
  if (auto* d = std::get_if<double*>(&e.target)) {
    **d = yaml::asFiniteDouble(v, file, what);
  } else if (auto* i = std::get_if<int*>(&e.target)) {
    **i = yaml::as<int>(v, file, what, "an integer");
  } else if (auto* b = std::get_if<bool*>(&e.target)) {
    **b = yaml::as<bool>(v, file, what, "true or false");
  } else if (auto* vec = std::get_if<Vec3*>(&e.target)) {
    double x[3];
    yaml::asVec3(v, file, what, x);
    **vec = Vec3(x[0], x[1], x[2]);
  } else if (auto* list = std::get_if<std::vector<double>*>(&e.target)) {
    if (!v.IsSequence()) throw yaml::errorAt(v, file, ErrorKind::kBadValue, "'" + what + "': expected a list of numbers");
    std::vector<double> x;
    for (std::size_t k = 0; k < v.size(); ++k) x.push_back(yaml::asFiniteDouble(v[k], file, what));
    **list = std::move(x);
  } else if (auto* str = std::get_if<std::string*>(&e.target)) {
    **str = yaml::as<std::string>(v, file, what, "a string");
  } else if (auto* c = std::get_if<NamedChoice>(&e.target)) {
    const std::string s = v.IsScalar() ? v.Scalar() : std::string();
    if (!v.IsScalar() || !c->set(s))
      throw yaml::errorAt(v, file, ErrorKind::kBadValue, "'" + what + "': expected one of " + joined(c->names, ", "));
  }
}

std::string valueText(const OptionEntry& e) {
  if (auto* d = std::get_if<double*>(&e.target)) return number(**d);
  if (auto* i = std::get_if<int*>(&e.target)) return std::to_string(**i);
  if (auto* b = std::get_if<bool*>(&e.target)) return **b ? "true" : "false";
  if (auto* vec = std::get_if<Vec3*>(&e.target))
    return "[" + number((**vec).x()) + ", " + number((**vec).y()) + ", " + number((**vec).z()) + "]";
  if (auto* list = std::get_if<std::vector<double>*>(&e.target)) {
    std::string out = "[";
    for (std::size_t i = 0; i < (**list).size(); ++i) out += (i ? ", " : "") + number((**list)[i]);
    return out + "]";
  }
  if (auto* s = std::get_if<std::string*>(&e.target)) return **s;
  if (auto* c = std::get_if<NamedChoice>(&e.target)) return c->get();
  return "";
}

void keys(const std::vector<OptionEntry>& entries, const std::string& prefix, std::vector<std::string>& out) {
  for (const auto& e : entries) {
    const std::string k = prefix.empty() ? e.key : prefix + "." + e.key;
    if (e.children.empty())
      out.push_back(k);
    else
      keys(e.children, k, out);
  }
}

}  // namespace

OptionEntry section(std::string key, std::string doc, std::vector<OptionEntry> children) {
  return OptionEntry{std::move(key), std::move(doc), std::monostate{}, std::move(children)};
}

void readOptions(const std::vector<OptionEntry>& schema, const YAML::Node& node, const std::string& file,
                 const std::string& path) {
  if (!node.IsDefined() || node.IsNull()) return;
  if (!node.IsMap()) throw yaml::errorAt(node, file, ErrorKind::kBadValue, "'" + path + "': expected a map");
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    const OptionEntry* e = nullptr;
    for (const auto& c : schema)
      if (c.key == key) e = &c;
    const std::string what = path.empty() ? key : path + "." + key;
    if (e == nullptr)
      throw yaml::errorAt(it->first, file, ErrorKind::kBadValue,
                          "unknown key '" + what + "' (expected one of: " + keysOf(schema) + ")");
    if (!e->children.empty())
      readOptions(e->children, it->second, file, what);
    else
      readField(*e, it->second, file, what);
  }
}

std::string writeOptions(const std::vector<OptionEntry>& schema, int indent) {
  const std::string pad(static_cast<std::size_t>(indent), ' ');
  std::string out;
  for (const auto& e : schema) {
    if (!e.children.empty()) {
      out += pad + e.key + ":  # " + e.doc + "\n";
      out += writeOptions(e.children, indent + 2);
      continue;
    }
    std::string doc = e.doc;
    if (const auto* c = std::get_if<NamedChoice>(&e.target)) doc += " (" + joined(c->names, " | ") + ")";
    out += pad + e.key + ": " + valueText(e) + "  # " + doc + "\n";
  }
  return out;
}

std::vector<std::string> optionKeys(const std::vector<OptionEntry>& schema) {
  std::vector<std::string> out;
  keys(schema, "", out);
  return out;
}

}  // namespace proprio::config
