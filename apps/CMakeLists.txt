# The sweep library (studies at scale), under the CLI.
add_subdirectory(sweep)

# The proprio command-line tool: one file per subcommand, all on top of the libraries.
file(GLOB proprio_cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/proprio/*.cpp)
add_executable(proprio ${proprio_cli_sources})
target_link_libraries(proprio PRIVATE proprio::core proprio::datasets proprio::sweep CLI11::CLI11 nlohmann_json::nlohmann_json proprio_build_flags)
foreach(lib filter factors smoother sim eval bag)
  if(TARGET proprio::${lib})
    target_link_libraries(proprio PRIVATE proprio::${lib})
    string(TOUPPER ${lib} LIB)
    target_compile_definitions(proprio PRIVATE PROPRIO_HAVE_${LIB}=1)
  endif()
endforeach()
target_compile_definitions(proprio PRIVATE PROPRIO_VERSION="${PROJECT_VERSION}" PROPRIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(PROPRIO_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
