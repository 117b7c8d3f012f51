# proprio::eval: association, alignment, metrics, comparison tables, and the figure renderer.
proprio_test(NAME test_eval
  SOURCES
    test_alignment.cpp
    test_metrics.cpp
    test_report.cpp
    test_render.cpp
  DEPS proprio::eval proprio_test_helpers
  TIMEOUT 120)
