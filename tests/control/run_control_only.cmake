# Configures, builds and tests the control runtime alone (TOOLFRAME_CONTROL_ONLY: Eigen and
# nlohmann-json, no OpenCV, PCL, Ceres or assimp found or on the include path) in WORK_DIR.
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK_DIR} -G ${GENERATOR}
                  -DTOOLFRAME_CONTROL_ONLY=ON -DTOOLFRAME_BUILD_BENCHMARKS=OFF -DTOOLFRAME_WERROR=ON
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "control-only configure failed (${rc})")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "control-only build failed (${rc})")
endif()
execute_process(COMMAND ${CMAKE_CTEST_COMMAND} --test-dir ${WORK_DIR} --output-on-failure
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "control-only tests failed (${rc})")
endif()
