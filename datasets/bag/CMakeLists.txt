# A self-contained ROS1 bag (format 2.0) reader and a message decoder driven by each connection's
# embedded message definition (datasets/bag/README.md). Chunks: none, bz2 (libbz2), lz4 (liblz4).
# The importer (import_map.hpp, import.hpp) turns a bag into a dataset (proprio::datasets).
find_package(PkgConfig REQUIRED)
pkg_check_modules(PROPRIO_LZ4 REQUIRED IMPORTED_TARGET liblz4)
find_package(BZip2 REQUIRED)
proprio_library(NAME bag
  SOURCES
    src/bag_reader.cpp
    src/compression.cpp
    src/message_schema.cpp
    src/message_value.cpp
    src/import_map.cpp
    src/import.cpp
  DEPS proprio::core proprio::datasets
  PRIVATE_DEPS PkgConfig::PROPRIO_LZ4 BZip2::BZip2 nlohmann_json::nlohmann_json)
