# proprio::legged: the measurement models every estimator shares, on top of proprio::core -- the
# sample type, the IMU front end, GRF + contact (binary and soft), the leg kinematics cache, leg
# odometry, the initial state and the estimator boundary (estimate, sink, Estimator).
# Estimators depend on this library, never on each other (docs/architecture.md).
proprio_library(NAME legged
  SOURCES
    src/imu_front_end.cpp
    src/leg_kinematics_cache.cpp
    src/contact.cpp
    src/soft_contact.cpp
    src/leg_odometry.cpp
    src/option_schemas.cpp
    src/compliance.cpp
    src/terrain_map.cpp
    src/stance.cpp
    src/gap.cpp
    src/sensor_monitor.cpp
    src/motion_monitor.cpp
  DEPS proprio::core)
