# proprio::datasets: CSV parser, dataset reader/writer, malformed corpus, summary, playback, outputs.
proprio_test(NAME test_datasets
  SOURCES
    test_outputs.cpp
  DEPS proprio::datasets
  TIMEOUT 120)
