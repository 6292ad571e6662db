toolframe_add_test(toolframe_tactile_test SOURCES tactile_test.cpp DEPS toolframe::tactile)
