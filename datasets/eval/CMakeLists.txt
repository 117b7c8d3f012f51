# Evaluation against ground truth: association, alignment, metrics, comparison tables.
proprio_library(NAME eval
  SOURCES
    src/alignment.cpp
    src/association.cpp
    src/evaluate.cpp
    src/report.cpp
    src/run_folder.cpp
  DEPS proprio::datasets nlohmann_json::nlohmann_json)
