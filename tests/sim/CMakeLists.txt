proprio_test(NAME test_sim SOURCES test_sim.cpp DEPS proprio::sim proprio::filter TIMEOUT 300)
proprio_test(NAME test_sim_mujoco SOURCES test_sim_mujoco.cpp DEPS proprio::sim proprio_mujoco_lib TIMEOUT 600)
proprio_test(NAME test_scenarios SOURCES test_scenarios.cpp DEPS proprio::sim TIMEOUT 600)
