# proprio::filter: the paper's causal estimator (Fahmi et al. 2021, eqs. 2-9; Fink et al. 2020):
# GRF + contact, leg odometry, NLO (Grip et al. 2015), XKF (Johansen et al. 2017), LTV KF.
proprio_library(NAME filter
  SOURCES
    src/attitude_observer.cpp
    src/xkf.cpp
    src/ltv_kf.cpp
    src/terrain_kf.cpp
    src/proprio_filter.cpp
    src/options_yaml.cpp
  DEPS proprio::legged)
