# proprio::filter: GRF + contact, leg odometry, NLO, XKF, LTV KF and the whole streaming filter.
proprio_test(NAME test_filter
  SOURCES
    test_contact.cpp
    test_leg_odometry.cpp
    test_attitude_observer.cpp
    test_xkf.cpp
    test_ltv_kf.cpp
  DEPS proprio::filter
  TIMEOUT 120)
