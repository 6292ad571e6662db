# Install toolframe into a temporary prefix and build a tiny consumer against the exported package.
add_test(NAME toolframe_package_consumer
  COMMAND ${CMAKE_COMMAND}
    -DBINARY_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
    -DSAMPLE=${PROJECT_SOURCE_DIR}/datasets/third_party/contract-samples/tool-single.json
    -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set_tests_properties(toolframe_package_consumer PROPERTIES LABELS "package" TIMEOUT 600)
