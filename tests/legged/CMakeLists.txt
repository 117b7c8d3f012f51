# proprio::legged: GRF + contact, soft contact, leg kinematics cache, leg odometry, IMU front end.
proprio_test(NAME test_legged
  SOURCES
    test_contact.cpp
    test_contact_sources.cpp
    test_leg_odometry.cpp
    test_imu_front_end.cpp
    test_compliance.cpp
    test_terrain_models.cpp
  DEPS proprio::legged proprio_test_helpers
  TIMEOUT 120)
