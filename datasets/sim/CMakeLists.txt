# The HyQ trotting simulator (datasets/SIMULATION.md).
proprio_library(NAME sim
  SOURCES
    src/simulator.cpp
  DEPS proprio::datasets proprio::core)
