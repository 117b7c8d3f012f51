# proprio::core: SO(3), IMU, robot model, leg kinematics and dynamics, loader, errors, atomic output.
proprio_test(NAME test_core
  SOURCES
    test_so3.cpp
    test_robot_model.cpp
    test_leg_dynamics.cpp
    test_robot_loader.cpp
    test_atomic_output.cpp
    test_fast_paths.cpp
    test_unitree_like.cpp
  DEPS proprio::core proprio_test_helpers
  TIMEOUT 120)
