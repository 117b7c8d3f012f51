# proprio::bag: bags written at test time by make_bags.py (Debian's python3-rosbag and message
# packages, genpy for a custom type), read and decoded; malformed bags; the bag-info command.
set(PROPRIO_TEST_BAG_DIR ${CMAKE_CURRENT_BINARY_DIR}/bags)
add_test(NAME BagFiles.Generate
         COMMAND ${CMAKE_COMMAND} -E env /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/make_bags.py suite ${PROPRIO_TEST_BAG_DIR})
set_tests_properties(BagFiles.Generate PROPERTIES FIXTURES_SETUP proprio_bag_files TIMEOUT 60)

proprio_test(NAME test_bag
  SOURCES test_bag_reader.cpp test_message.cpp
  DEPS proprio::bag proprio_test_helpers nlohmann_json::nlohmann_json
  TIMEOUT 120
  PROPERTIES FIXTURES_REQUIRED proprio_bag_files)
target_compile_definitions(test_bag PRIVATE PROPRIO_TEST_BAG_DIR="${PROPRIO_TEST_BAG_DIR}"
                                            PROPRIO_MAKE_BAGS="${CMAKE_CURRENT_SOURCE_DIR}/make_bags.py")

proprio_test(NAME test_bag_cli
  SOURCES test_bag_cli.cpp
  DEPS proprio::bag proprio_test_helpers
  TIMEOUT 120
  PROPERTIES FIXTURES_REQUIRED proprio_bag_files)
add_dependencies(test_bag_cli proprio)
target_compile_definitions(test_bag_cli PRIVATE PROPRIO_CLI="$<TARGET_FILE:proprio>"
                                                PROPRIO_TEST_BAG_DIR="${PROPRIO_TEST_BAG_DIR}"
                                                PROPRIO_MAKE_BAGS="${CMAKE_CURRENT_SOURCE_DIR}/make_bags.py")

# proprio import bag: the library (parseImportMap, importBag) and the command, on the suite's bags,
# the shipped maps (datasets/bag/maps) and a simulated log written into a bag by make_bags.py.
proprio_test(NAME test_bag_import
  SOURCES test_bag_import.cpp
  DEPS proprio::bag proprio::datasets proprio_test_helpers nlohmann_json::nlohmann_json
  TIMEOUT 300
  PROPERTIES FIXTURES_REQUIRED proprio_bag_files)
add_dependencies(test_bag_import proprio)
target_compile_definitions(test_bag_import PRIVATE PROPRIO_CLI="$<TARGET_FILE:proprio>"
                                                   PROPRIO_TEST_BAG_DIR="${PROPRIO_TEST_BAG_DIR}"
                                                   PROPRIO_MAKE_BAGS="${CMAKE_CURRENT_SOURCE_DIR}/make_bags.py")
