toolframe_add_test(toolframe_tip_estimation_test
  SOURCES estimator_test.cpp nelder_mead_test.cpp DEPS toolframe::tip_estimation)
