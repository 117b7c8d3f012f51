#include "proprio/core/yaml_util.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

namespace proprio::yaml {

YAML::Node loadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(ErrorKind::kIo, path.string(), 0, 0, "cannot open file for reading");
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    return YAML::Load(ss.str());
  } catch (const YAML::ParserException& e) {
    throw InputError(ErrorKind::kBadYaml, path.string(), e.mark.line + 1, e.mark.column + 1, e.msg);
  }
}

InputError errorAt(const YAML::Node& node, const std::string& file, ErrorKind kind, const std::string& message) {
  const YAML::Mark m = node.Mark();
  const bool valid = m.line >= 0 && m.column >= 0 && !(m.pos == -1);
  return InputError(kind, file, valid ? m.line + 1 : 0, valid ? m.column + 1 : 0, message);
}

YAML::Node require(const YAML::Node& node, const std::string& key, const std::string& file) {
  if (!node.IsMap()) throw errorAt(node, file, ErrorKind::kBadValue, "expected a map holding '" + key + "'");
  YAML::Node child = node[key];
  if (!child.IsDefined() || child.IsNull())
    throw errorAt(node, file, ErrorKind::kMissingKey, "missing key '" + key + "'");
  return child;
}

void rejectUnknownKeys(const YAML::Node& node, std::initializer_list<const char*> allowed, const std::string& file,
                       const std::string& where) {
  if (!node.IsMap()) return;
  for (const auto& kv : node) {
    const std::string key = kv.first.Scalar();
    bool known = false;
    std::string list;
    for (const char* a : allowed) {
      known = known || key == a;
      list += (list.empty() ? "" : ", ") + std::string(a);
    }
    if (!known)
      throw errorAt(kv.first, file, ErrorKind::kBadValue,
                    "unknown key '" + key + "' in " + where + " (expected one of: " + list + ")");
  }
}

double asFiniteDouble(const YAML::Node& node, const std::string& file, const std::string& what) {
  const double v = as<double>(node, file, what, "a number");
  if (!std::isfinite(v)) throw errorAt(node, file, ErrorKind::kNonFinite, "'" + what + "' must be finite");
  return v;
}

void asVec3(const YAML::Node& node, const std::string& file, const std::string& what, double out[3]) {
  if (!node.IsSequence() || node.size() != 3)
    throw errorAt(node, file, ErrorKind::kBadValue, "'" + what + "': expected a list of 3 numbers");
  for (std::size_t i = 0; i < 3; ++i) out[i] = asFiniteDouble(node[i], file, what);
}

}  // namespace proprio::yaml
