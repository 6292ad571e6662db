toolframe_add_test(toolframe_camera_test
  SOURCES pinhole_test.cpp stereo_test.cpp calibration_io_test.cpp rectify_test.cpp
  DEPS toolframe::camera opencv_calib3d)
