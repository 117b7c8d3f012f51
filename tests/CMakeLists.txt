# One sub-folder per library under test; each adds its binaries with proprio_test(). A fuzz-only
# build (PROPRIO_FUZZ=ON, PROPRIO_BUILD_TESTS=OFF) adds only the fuzz harnesses.
if(NOT PROPRIO_BUILD_TESTS)
  add_subdirectory(fuzz)
  return()
endif()
file(GLOB proprio_test_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT proprio_test_dirs)
foreach(dir ${proprio_test_dirs})
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${dir} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
