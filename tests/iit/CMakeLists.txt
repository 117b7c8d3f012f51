# proprio import iit / export iit (datasets/IIT.md): the Vicon angle conversion, a simulated log
# exported to the IIT DLS layout and imported back, proprio run on it, malformed files and refusals.
proprio_test(NAME test_iit SOURCES test_iit.cpp DEPS proprio::datasets proprio_test_helpers TIMEOUT 300)
add_dependencies(test_iit proprio)
target_compile_definitions(test_iit PRIVATE PROPRIO_CLI="$<TARGET_FILE:proprio>")
