# proprio::factors: manifolds, IMU preintegration, factors' Jacobians, marginalization.
proprio_test(NAME test_factors
  SOURCES
    test_state_manifold.cpp
    test_preintegration.cpp
    test_factor_jacobians.cpp
    test_marginalization.cpp
    test_terrain_factors.cpp
  DEPS proprio::factors GTest::gmock
  TIMEOUT 120)
