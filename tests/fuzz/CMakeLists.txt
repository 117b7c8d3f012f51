# libFuzzer harnesses (PROPRIO_FUZZ=ON, clang; `./proprio.sh fuzz` builds build-fuzz/ and runs
# them). Every proprio target of this build carries ASan + UBSan and libFuzzer's coverage
# (CMakeLists.txt); each harness links libFuzzer's main. See tests/fuzz/README.md.
#
# CTest replays, once each, the seed corpus (corpus/<harness>/: valid inputs) and the malformed
# regressions (regressions/<harness>/: inputs that once crashed, hung or were refused wrongly):
# tests fuzz.<harness>.seeds and fuzz.<harness>.regressions, label `fuzz`.
if(NOT PROPRIO_FUZZ)
  return()
endif()

set(proprio_fuzzers csv meta_yaml robot_yaml urdf bag)
set(fuzz_deps_csv proprio::datasets)
set(fuzz_deps_meta_yaml proprio::datasets)
set(fuzz_deps_robot_yaml proprio::core)
set(fuzz_deps_urdf proprio::core)
set(fuzz_deps_bag proprio::bag)

foreach(h ${proprio_fuzzers})
  add_executable(fuzz_${h} fuzz_${h}.cpp)
  target_link_libraries(fuzz_${h} PRIVATE ${fuzz_deps_${h}} proprio_build_flags)
  target_link_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
  foreach(set corpus regressions)
    file(GLOB inputs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${set}/${h}/*)
    if(inputs)
      set(name fuzz.${h}.seeds)
      if(set STREQUAL "regressions")
        set(name fuzz.${h}.regressions)
      endif()
      # Files (not a folder) on the command line: libFuzzer runs each once and exits non-zero at
      # the first crash, sanitizer report or timeout.
      add_test(NAME ${name} COMMAND fuzz_${h} -timeout=10 -rss_limit_mb=2048 ${inputs})
      set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT 300
        ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
    endif()
  endforeach()
endforeach()
# readMeta is the dataset reader's private per-file parser.
target_include_directories(fuzz_meta_yaml PRIVATE ${PROJECT_SOURCE_DIR}/datasets/src)
