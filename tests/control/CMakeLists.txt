toolframe_add_test(toolframe_control_test SOURCES control_test.cpp tactile_control_test.cpp
  DEPS toolframe::control)
if(NOT TOOLFRAME_CONTROL_ONLY)
  # The runtime is embeddable: it builds and passes its tests with Eigen and nlohmann-json only.
  add_test(NAME toolframe_control_only_build
    COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/control-only -DGENERATOR=${CMAKE_GENERATOR}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/run_control_only.cmake)
  set_tests_properties(toolframe_control_only_build PROPERTIES LABELS "package" TIMEOUT 900)
endif()
