# Camera models, calibration files and stereo rectification (docs/camera.md). OpenCV headers only
# in rectify.h (hence opencv_core public) and in the .cpp files.
toolframe_add_library(camera
  SOURCES pinhole.cpp stereo.cpp calibration_io.cpp rectify.cpp
  PUBLIC_DEPS toolframe::core opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_calib3d)
