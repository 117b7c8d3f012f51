# Helpers shared by several test binaries.
# proprio_test_alloc_counter: counts heap allocations (malloc family, or operator new under ASan
# and TSan)
# between startCountingAllocations() and stopCountingAllocations().
add_library(proprio_test_alloc_counter STATIC alloc_counter.cpp)
target_include_directories(proprio_test_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(proprio_test_alloc_counter PRIVATE proprio_build_flags)

# proprio_test_helpers: header-only helpers (temp_dir.hpp: a self-removing scratch folder).
add_library(proprio_test_helpers INTERFACE)
target_include_directories(proprio_test_helpers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
