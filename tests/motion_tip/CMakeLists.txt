toolframe_add_test(toolframe_motion_tip_test
  SOURCES stages_test.cpp detector_test.cpp tracker_test.cpp
  DEPS toolframe::motion_tip toolframe::dataset opencv_imgproc)
