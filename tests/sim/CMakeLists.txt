proprio_test(NAME test_sim SOURCES test_sim.cpp DEPS proprio::sim proprio::legged TIMEOUT 300)
proprio_test(NAME test_sim_mujoco SOURCES test_sim_mujoco.cpp DEPS proprio::sim proprio_mujoco_lib TIMEOUT 600)
proprio_test(NAME test_scenarios SOURCES test_scenarios.cpp DEPS proprio::sim TIMEOUT 600)
# The sweep script on 8 s logs (every scenario, both engines, every estimator): the binary.
proprio_test(NAME test_sweep SOURCES test_sweep.cpp DEPS proprio_test_helpers TIMEOUT 900 LABELS slow)
add_dependencies(test_sweep proprio)
target_compile_definitions(test_sweep PRIVATE PROPRIO_CLI="$<TARGET_FILE:proprio>")
# The terrain-aware estimators' targets (issue 13) on both engines' scenarios, through the binary.
proprio_test(NAME test_terrain_targets SOURCES test_terrain_targets.cpp DEPS proprio::datasets nlohmann_json::nlohmann_json proprio_test_helpers
  TIMEOUT 900 LABELS slow)
add_dependencies(test_terrain_targets proprio)
target_compile_definitions(test_terrain_targets PRIVATE PROPRIO_CLI="$<TARGET_FILE:proprio>")
proprio_test(NAME test_sim_events SOURCES test_events.cpp DEPS proprio::sim TIMEOUT 300)
