// FilterOptions <-> YAML (the `filter:` section of a proprio configuration file). Absent keys keep
// their defaults; an unknown key, a value of the wrong type or a value that fails validate() is an
// InputError with the file, line and column of the offending node.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>

#include "proprio/filter/proprio_filter.hpp"

namespace proprio::filter {

/// Reads `section` (a map, or undefined/null for all defaults) over `base`. `file` names the
/// configuration file in errors. The result is validated.
FilterOptions filterOptionsFromYaml(const YAML::Node& section, const std::string& file, FilterOptions base = {});

/// YAML text of every option (without the `filter:` key), one `key: value  # [unit] meaning`
/// line each, nested per component. Reading it back gives the same options bit for bit.
std::string filterOptionsToYaml(const FilterOptions& options);

}  // namespace proprio::filter
