# proprio::datasets: CSV parser, dataset reader/writer and streaming readers, malformed corpus,
# summary, playback, outputs and their threaded writer.
proprio_test(NAME test_datasets
  SOURCES
    test_csv.cpp
    test_dataset.cpp
    test_malformed.cpp
    test_outputs.cpp
    test_output_writer.cpp
  DEPS proprio::datasets proprio_test_alloc_counter
  TIMEOUT 120)
