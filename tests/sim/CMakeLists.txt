proprio_test(NAME test_sim SOURCES test_sim.cpp DEPS proprio::sim proprio::legged TIMEOUT 300)
