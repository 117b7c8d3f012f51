# proprio::filter: NLO, XKF, LTV KF and the whole streaming filter.
proprio_test(NAME test_filter
  SOURCES
    test_attitude_observer.cpp
    test_xkf.cpp
    test_ltv_kf.cpp
    test_proprio_filter.cpp
  DEPS proprio::filter proprio_test_helpers
  TIMEOUT 120)

# Its own binary: the allocation counter (tests/common) interposes malloc / operator new.
proprio_test(NAME test_filter_alloc
  SOURCES test_filter_alloc.cpp
  DEPS proprio::filter proprio_test_alloc_counter proprio_test_helpers
  TIMEOUT 60)

# Against the simulator's ground truth: GRF, leg odometry, attitude and the paper's findings.
proprio_test(NAME test_filter_sim
  SOURCES test_filter_sim.cpp
  DEPS proprio::filter proprio::sim proprio::datasets
  TIMEOUT 240)
