# Tactile sensors and features (docs/tactile.md): the flat array, the curved fingertip, the
# recordings. OpenCV (connected components, Hough) stays inside features.cpp.
toolframe_add_library(tactile
  SOURCES array.cpp features.cpp fingertip.cpp recording.cpp
  PUBLIC_DEPS toolframe::core toolframe::dataset
  PRIVATE_DEPS opencv_imgproc)
