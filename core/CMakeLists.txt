proprio_library(NAME core
  SOURCES
    src/error.cpp
    src/so3.cpp
    src/robot_model.cpp
    src/leg_kinematics.cpp
    src/imu.cpp
    src/yaml_util.cpp
    src/option_schema.cpp
    src/robot_loader.cpp
    src/atomic_output.cpp
  DEPS Eigen3::Eigen yaml-cpp
  PRIVATE_DEPS urdfdom::urdfdom_model)
target_compile_definitions(proprio_core PRIVATE PROPRIO_ROBOTS_DIR="${PROPRIO_ROBOTS_DIR}")
add_subdirectory(legged)
