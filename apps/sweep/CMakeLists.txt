# proprio::sweep: studies at scale (docs/sweep.md): the spec, the content hashes, the plan, the
# local and slurm backends, the tables. Driven by `proprio sweep` and its tests and benchmark.
find_package(Threads REQUIRED)
proprio_library(NAME sweep
  SOURCES
    src/hash.cpp
    src/study.cpp
    src/runner.cpp
    src/results.cpp
  DEPS proprio::core yaml-cpp nlohmann_json::nlohmann_json
  PRIVATE_DEPS Threads::Threads)
