cmake_minimum_required(VERSION 3.22)
project(proprio VERSION 0.1.0 LANGUAGES CXX)

# ---------------------------------------------------------------------------
# Options
# ---------------------------------------------------------------------------
option(PROPRIO_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
# PROPRIO_SANITIZE: OFF, address or address,undefined (both AddressSanitizer +
# UndefinedBehaviorSanitizer, a UB report fatal; ON means this too: `./proprio.sh asan` builds
# build-asan/ with it) or thread (ThreadSanitizer: `./proprio.sh tsan` builds build-tsan/ with it).
set(PROPRIO_SANITIZE OFF CACHE STRING "Sanitizers: OFF, address,undefined (ASan + UBSan; also: address) or thread (TSan)")
set_property(CACHE PROPRIO_SANITIZE PROPERTY STRINGS OFF address,undefined address thread)
# PROPRIO_FUZZ: the libFuzzer harnesses of tests/fuzz (clang only; `./proprio.sh fuzz` builds
# build-fuzz/ with it). Implies PROPRIO_SANITIZE=address,undefined, and every proprio target is
# built with libFuzzer's coverage instrumentation.
option(PROPRIO_FUZZ "Build the libFuzzer harnesses (tests/fuzz; needs clang)" OFF)
option(PROPRIO_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PROPRIO_BUILD_BENCH "Build the Google Benchmark programs" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# ---------------------------------------------------------------------------
# Dependencies (Debian 12 packages; see proprio.sh)
# ---------------------------------------------------------------------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Ceres 2.1 REQUIRED)
if(PROPRIO_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(PROPRIO_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# ---------------------------------------------------------------------------
# Common compile settings, applied per target through proprio_target_defaults()
# ---------------------------------------------------------------------------
add_library(proprio_build_flags INTERFACE)
target_compile_options(proprio_build_flags INTERFACE -Wall -Wextra -Wpedantic
  -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Wunused -Woverloaded-virtual)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(proprio_build_flags INTERFACE -Wshadow=local)  # GCC's; clang (the fuzz build) has no =local
endif()
# GCC 12 reports -Wrestrict inside libstdc++'s std::string operator+ at -O2 (GCC bug 105329),
# a false positive in code we do not own.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(proprio_build_flags INTERFACE -Wno-restrict)
endif()
if(PROPRIO_WERROR)
  target_compile_options(proprio_build_flags INTERFACE -Werror)
endif()
string(TOLOWER "${PROPRIO_SANITIZE}" proprio_sanitize)
if(PROPRIO_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PROPRIO_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  if(proprio_sanitize MATCHES "^(off|false|0|no|)$")
    set(proprio_sanitize address)
  endif()
endif()
if(proprio_sanitize MATCHES "^(address|address,undefined|undefined,address|on|true|1|yes)$")
  target_compile_options(proprio_build_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined)
  target_link_options(proprio_build_flags INTERFACE -fsanitize=address,undefined)
  if(PROPRIO_FUZZ)
    # Coverage for libFuzzer in every target; the harnesses link -fsanitize=fuzzer (tests/fuzz).
    target_compile_options(proprio_build_flags INTERFACE -fsanitize=fuzzer-no-link)
  endif()
elseif(PROPRIO_FUZZ)
  message(FATAL_ERROR "PROPRIO_FUZZ: PROPRIO_SANITIZE=${PROPRIO_SANITIZE}, expected OFF or address,undefined")
elseif(proprio_sanitize STREQUAL "thread")
  # Every proprio target is instrumented (the libraries through proprio_build_flags, which each
  # links privately, the programs and tests directly); -O1 keeps the reports' stacks readable.
  target_compile_options(proprio_build_flags INTERFACE -fsanitize=thread -fno-omit-frame-pointer -O1)
  target_link_options(proprio_build_flags INTERFACE -fsanitize=thread)
elseif(NOT proprio_sanitize MATCHES "^(off|false|0|no|)$")
  message(FATAL_ERROR "PROPRIO_SANITIZE=${PROPRIO_SANITIZE}: expected OFF, address,undefined (or address) or thread")
endif()
# Debug builds fill every Eigen matrix with NaN so that a read before write shows up.
target_compile_definitions(proprio_build_flags INTERFACE $<$<CONFIG:Debug>:EIGEN_INITIALIZE_MATRICES_BY_NAN>)

# proprio_library(NAME <short> SOURCES ... DEPS ...): a library target proprio_<short> with the
# alias proprio::<short>, public headers in <folder>/include.
function(proprio_library)
  cmake_parse_arguments(PL "" "NAME;INCLUDE_DIR" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(proprio_${PL_NAME} ${PL_SOURCES})
  add_library(proprio::${PL_NAME} ALIAS proprio_${PL_NAME})
  if(NOT PL_INCLUDE_DIR)
    set(PL_INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/include)
  endif()
  target_include_directories(proprio_${PL_NAME} PUBLIC $<BUILD_INTERFACE:${PL_INCLUDE_DIR}>)
  target_link_libraries(proprio_${PL_NAME} PUBLIC ${PL_DEPS} PRIVATE proprio_build_flags ${PL_PRIVATE_DEPS})
  set_target_properties(proprio_${PL_NAME} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# proprio_test(NAME <name> SOURCES ... DEPS ... [TIMEOUT s] [LABELS ...] [PROPERTIES key value ...]):
# one GoogleTest binary, registered with CTest test by test (PROPERTIES are added to every test,
# e.g. FIXTURES_REQUIRED).
function(proprio_test)
  cmake_parse_arguments(PT "" "NAME;TIMEOUT" "SOURCES;DEPS;LABELS;PROPERTIES" ${ARGN})
  if(NOT PT_TIMEOUT)
    set(PT_TIMEOUT 300)
  endif()
  add_executable(${PT_NAME} ${PT_SOURCES})
  target_link_libraries(${PT_NAME} PRIVATE ${PT_DEPS} GTest::gtest GTest::gtest_main proprio_build_flags)
  target_compile_definitions(${PT_NAME} PRIVATE PROPRIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # An empty LABELS value would be dropped on the way to set_tests_properties and shift the
  # key/value pairs after it: LABELS only when there are labels.
  set(pt_properties TIMEOUT ${PT_TIMEOUT})
  if(PT_LABELS)
    list(APPEND pt_properties LABELS "${PT_LABELS}")
  endif()
  gtest_discover_tests(${PT_NAME} DISCOVERY_TIMEOUT 60 PROPERTIES ${pt_properties} ${PT_PROPERTIES})
endfunction()

# Where the shipped robots live, compiled into the loader so `--robot hyq` works from any directory.
set(PROPRIO_ROBOTS_DIR "${PROJECT_SOURCE_DIR}/datasets/robots")

# ---------------------------------------------------------------------------
# Libraries, apps, tests. Folders that later work adds are picked up when present.
# ---------------------------------------------------------------------------
add_subdirectory(core)
add_subdirectory(datasets)
foreach(dir filter factors smoother)
  if(EXISTS ${PROJECT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
add_subdirectory(apps)

if(PROPRIO_BUILD_TESTS OR PROPRIO_FUZZ)
  include(GoogleTest)
  enable_testing()
  add_subdirectory(tests)
endif()
