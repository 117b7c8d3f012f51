# Benchmarks: every bench_<name>.cpp is one Google Benchmark program, linked against every
# proprio library that exists. `./proprio.sh bench` runs them all (apps/bench/run.sh).
file(GLOB proprio_bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${proprio_bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE proprio::core proprio::datasets benchmark::benchmark proprio_build_flags)
  foreach(lib legged filter factors smoother sim eval bag sweep)
    if(TARGET proprio::${lib})
      target_link_libraries(${name} PRIVATE proprio::${lib})
    endif()
  endforeach()
  target_compile_definitions(${name} PRIVATE PROPRIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
# bench_sweep drives the proprio binary.
if(TARGET bench_sweep)
  add_dependencies(bench_sweep proprio)
  target_compile_definitions(bench_sweep PRIVATE PROPRIO_CLI="$<TARGET_FILE:proprio>")
endif()
