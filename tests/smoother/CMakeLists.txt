# proprio::smoother: linear-Gaussian equivalence of the machinery, smoother behaviour on short
# simulated logs, and the 300 s filter-vs-smoother comparison (one fixture per binary).
proprio_test(NAME test_smoother
  SOURCES
    test_linear_equivalence.cpp
  DEPS proprio::smoother
  TIMEOUT 120)

proprio_test(NAME test_smoother_short
  SOURCES
    test_smoother_short.cpp
  DEPS proprio::smoother proprio::sim proprio::eval
  TIMEOUT 120)

proprio_test(NAME test_smoother_sim300
  SOURCES
    test_smoother_sim300.cpp
  DEPS proprio::smoother proprio::filter proprio::sim proprio::eval
  TIMEOUT 400
  LABELS slow)
