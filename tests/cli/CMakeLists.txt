# End-to-end checks of the proprio binary: exit codes, error positions, no partial output.
proprio_test(NAME test_cli SOURCES test_cli.cpp DEPS proprio::datasets proprio_test_helpers TIMEOUT 300)
add_dependencies(test_cli proprio)
target_compile_definitions(test_cli PRIVATE PROPRIO_CLI="$<TARGET_FILE:proprio>")

# Sensor faults x estimators: `proprio faults` copies of a simulated log, re-estimated (the README's table).
proprio_test(NAME test_faults SOURCES test_faults.cpp DEPS proprio::datasets proprio::eval nlohmann_json::nlohmann_json TIMEOUT 600)
add_dependencies(test_faults proprio)
target_compile_definitions(test_faults PRIVATE PROPRIO_CLI="$<TARGET_FILE:proprio>")

# SIGKILL at random moments (no partial OUT, the next run cleans up) and byte-identical outputs
# across runs and OpenMP thread counts.
proprio_test(NAME test_kill SOURCES test_kill.cpp DEPS proprio::datasets TIMEOUT 600)
add_dependencies(test_kill proprio)
target_compile_definitions(test_kill PRIVATE PROPRIO_CLI="$<TARGET_FILE:proprio>")

# contact.source torque | foot_force | given end to end on short simulated logs (both engines),
# foot_force and given on logs without joint torques; the missing-stream errors.
proprio_test(NAME test_contact_sources SOURCES test_contact_sources.cpp DEPS proprio::datasets nlohmann_json::nlohmann_json TIMEOUT 600)
add_dependencies(test_contact_sources proprio)
target_compile_definitions(test_contact_sources PRIVATE PROPRIO_CLI="$<TARGET_FILE:proprio>")
