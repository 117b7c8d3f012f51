# The library graph of docs/architecture.md: estimators share models only through core/.
add_test(NAME Architecture.EstimatorsShareModelsOnlyThroughCore
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_includes.cmake)
# The check itself fails on a tree with a smoother file that includes a filter header.
add_test(NAME Architecture.CheckFailsOnAViolation
         COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/fixture_bad -P
                 ${CMAKE_CURRENT_SOURCE_DIR}/check_includes.cmake)
set_tests_properties(Architecture.CheckFailsOnAViolation PROPERTIES
  PASS_REGULAR_EXPRESSION "smoother/src/bad.cpp: #include \"proprio/filter/proprio_filter.hpp\"")

# The same rule on the link graph, at configure time.
foreach(lib smoother factors)
  if(TARGET proprio_${lib})
    get_target_property(deps proprio_${lib} LINK_LIBRARIES)
    foreach(forbidden proprio::filter proprio_filter)
      if(forbidden IN_LIST deps)
        message(FATAL_ERROR "proprio::${lib} links ${forbidden}: estimators share models only through core/")
      endif()
    endforeach()
  endif()
endforeach()
