toolframe_add_test(toolframe_levelset_test SOURCES chan_vese_test.cpp
  DEPS toolframe::levelset opencv_imgproc)
