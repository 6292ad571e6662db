toolframe_add_test(toolframe_formats_test SOURCES formats_test.cpp DEPS toolframe::formats)

# An independent implementation (numpy) of every convention reads what `toolframe export` writes;
# the worked examples of docs/export-formats.md must be what it writes today.
add_test(NAME toolframe_formats_independent_check
  COMMAND ${TOOLFRAME_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_examples.py $<TARGET_FILE:toolframe>
          ${PROJECT_SOURCE_DIR}/datasets/third_party/contract-samples/tool-single.json
          ${PROJECT_SOURCE_DIR}/docs/export-formats.md)
# ~170 runs of the binary at ~0.4 s each (loading its ~320 shared libraries): 75 s alone, more
# beside other tests.
set_tests_properties(toolframe_formats_independent_check PROPERTIES LABELS "e2e" TIMEOUT 300)
