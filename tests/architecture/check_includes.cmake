# The dependency rule of docs/architecture.md, checked on the sources: estimators share models only
# through core/ (proprio::core, proprio::legged). No file in smoother/ or factors/ includes a
# filter header, and no file in filter/ includes a smoother or factors header.
#   cmake -DROOT=<source tree> -P check_includes.cmake   (exit code 1 and the offending lines)
if(NOT ROOT)
  message(FATAL_ERROR "check_includes.cmake: pass -DROOT=<source tree>")
endif()
set(rules
  "smoother|proprio/filter/"
  "factors|proprio/filter/"
  "factors|proprio/smoother/"
  "filter|proprio/smoother/"
  "filter|proprio/factors/"
  "core|proprio/filter/"
  "core|proprio/smoother/"
  "core|proprio/factors/")
set(violations "")
foreach(rule ${rules})
  string(REPLACE "|" ";" parts "${rule}")
  list(GET parts 0 folder)
  list(GET parts 1 forbidden)
  file(GLOB_RECURSE sources "${ROOT}/${folder}/*.hpp" "${ROOT}/${folder}/*.cpp" "${ROOT}/${folder}/*.h")
  foreach(src ${sources})
    file(STRINGS "${src}" lines REGEX "#[ \t]*include[ \t]*[<\"]${forbidden}")
    foreach(line ${lines})
      file(RELATIVE_PATH rel "${ROOT}" "${src}")
      string(APPEND violations "  ${rel}: ${line}\n")
    endforeach()
  endforeach()
endforeach()
if(violations)
  message(FATAL_ERROR "estimators must share models only through core/ (docs/architecture.md):\n${violations}")
endif()
message(STATUS "dependency rule holds in ${ROOT}")
