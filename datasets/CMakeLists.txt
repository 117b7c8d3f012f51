# Dataset format v1: in-memory types, strict reader, atomic writer, playback, streaming readers,
# the estimator output files and their threaded writer.
proprio_library(NAME datasets
  SOURCES
    src/dataset.cpp
    src/csv.cpp
    src/io_util.cpp
    src/outputs.cpp
    src/output_writer.cpp
    src/reader.cpp
    src/writer.cpp
    src/summary.cpp
    src/playback.cpp
    src/stream.cpp
    src/faults.cpp
    src/iit.cpp
  DEPS proprio::legged)

# The simulator (proprio::sim), the evaluation tools (proprio::eval) and the ROS bag reader
# (proprio::bag) live in sub-folders.
foreach(sub sim eval bag)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
