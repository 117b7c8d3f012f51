# proprio::factors: Ceres factors on the navigation state (IMU preintegration, IMU and bias
# factors, leg-odometry velocity factors with contact weights, priors, marginalization).
proprio_library(NAME factors
  SOURCES
    src/state_manifold.cpp
    src/imu_preintegration.cpp
    src/imu_factor.cpp
    src/priors.cpp
    src/robust.cpp
    src/leg_odometry_factor.cpp
    src/split_state.cpp
    src/marginalization.cpp
    src/linear_factor.cpp
    src/terrain_factors.cpp
  DEPS proprio::legged Ceres::ceres)
