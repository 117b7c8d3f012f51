// Small helpers for reading YAML at the edges (robot configs, dataset meta.yaml, estimator
// configs) with errors that carry file, line and column.
#pragma once

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <initializer_list>
#include <string>

#include "proprio/core/error.hpp"

namespace proprio::yaml {

/// Parses a YAML file; throws InputError(kIo) when it cannot be read and kBadYaml (with the
/// parser's line and column) when it does not parse.
YAML::Node loadFile(const std::filesystem::path& path);

/// InputError at the node's position (yaml-cpp marks are 0-based; ours are 1-based).
InputError errorAt(const YAML::Node& node, const std::string& file, ErrorKind kind, const std::string& message);

/// The child `key` of map `node`; throws kMissingKey at the map's position when absent.
YAML::Node require(const YAML::Node& node, const std::string& key, const std::string& file);

/// node converted to T; throws kBadValue naming `what` and the expected type when it does not.
template <typename T>
T as(const YAML::Node& node, const std::string& file, const std::string& what, const char* expected) {
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    throw errorAt(node, file, ErrorKind::kBadValue, "'" + what + "': expected " + expected);
  }
}

/// Throws kBadValue at the first key of map `node` that is not in `allowed`
/// (a misspelt key is an error, not a silent default).
void rejectUnknownKeys(const YAML::Node& node, std::initializer_list<const char*> allowed, const std::string& file,
                       const std::string& where);

double asFiniteDouble(const YAML::Node& node, const std::string& file, const std::string& what);

/// Reads a 3-vector given as a sequence of three numbers.
void asVec3(const YAML::Node& node, const std::string& file, const std::string& what, double out[3]);

}  // namespace proprio::yaml
