toolframe_add_test(toolframe_stereo_tip_test
  SOURCES stages_test.cpp fuse_eval_test.cpp detector_test.cpp
  DEPS toolframe::stereo_tip toolframe::dataset toolframe::camera opencv_imgproc opencv_calib3d)
