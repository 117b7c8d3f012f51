# proprio::datasets: CSV parser, dataset reader/writer, malformed corpus, summary, playback, outputs.
proprio_test(NAME test_datasets
  SOURCES
    alloc_counter.cpp
    test_csv.cpp
    test_dataset.cpp
    test_malformed.cpp
    test_outputs.cpp
  DEPS proprio::datasets
  TIMEOUT 120)
