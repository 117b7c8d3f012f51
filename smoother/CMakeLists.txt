# proprio::smoother: the fixed-lag and batch factor-graph smoothers (Ceres) on the factors of
# proprio::factors, with the filter's contact detector and leg-odometry model.
proprio_library(NAME smoother
  SOURCES
    src/smoother.cpp
    src/options.cpp
  DEPS proprio::factors proprio::filter)
