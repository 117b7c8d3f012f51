# proprio::smoother: the fixed-lag and batch factor-graph smoothers (Ceres) on the factors of
# proprio::factors, with the shared measurement models of proprio::legged (never the filter's).
proprio_library(NAME smoother
  SOURCES
    src/window_graph.cpp
    src/interval.cpp
    src/smoother.cpp
    src/options.cpp
  DEPS proprio::factors proprio::legged)
