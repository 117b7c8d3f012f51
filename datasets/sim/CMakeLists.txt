# The simulators (datasets/SIMULATION.md): the home-made engine and the MuJoCo engine, with the
# scenarios, gait, sensor models and log writing they share.
# MuJoCo: Debian's libmujoco-dev (2.2.2). Its mujocoConfig.cmake names /usr/include/libqhull_r
# (a package it does not depend on), so the header and library are found directly.
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h REQUIRED)
find_library(MUJOCO_LIBRARY NAMES mujoco REQUIRED)
file(STRINGS ${MUJOCO_INCLUDE_DIR}/mujoco/mujoco.h mujoco_version_line REGEX "#define mjVERSION_HEADER")
string(REGEX MATCH "[0-9]+" mujoco_version "${mujoco_version_line}")
if(mujoco_version LESS 222)
  message(FATAL_ERROR "proprio needs MuJoCo >= 2.2.2 (libmujoco-dev); found header version ${mujoco_version}")
endif()
add_library(proprio_mujoco_lib INTERFACE)
target_include_directories(proprio_mujoco_lib SYSTEM INTERFACE ${MUJOCO_INCLUDE_DIR})
target_link_libraries(proprio_mujoco_lib INTERFACE ${MUJOCO_LIBRARY})
proprio_library(NAME sim
  SOURCES
    src/simulator.cpp
    src/home_ground.cpp
    src/trot.cpp
    src/sensors.cpp
    src/world.cpp
    src/scenario.cpp
    src/log.cpp
    src/mujoco_engine.cpp
    src/events.cpp
  DEPS proprio::datasets proprio::core proprio::legged
  PRIVATE_DEPS proprio_mujoco_lib)
