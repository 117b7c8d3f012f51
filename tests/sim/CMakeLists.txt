proprio_test(NAME test_sim SOURCES test_sim.cpp DEPS proprio::sim proprio::filter TIMEOUT 300)
