# End-to-end checks of the proprio binary: exit codes, error positions, no partial output.
proprio_test(NAME test_cli SOURCES test_cli.cpp DEPS proprio::datasets TIMEOUT 300)
add_dependencies(test_cli proprio)
target_compile_definitions(test_cli PRIVATE PROPRIO_CLI="$<TARGET_FILE:proprio>")
