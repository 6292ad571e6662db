toolframe_add_test(toolframe_core_test
  SOURCES json_test.cpp atomic_file_test.cpp progress_test.cpp geometry_test.cpp parallel_test.cpp allocator_test.cpp
  DEPS toolframe::core)
