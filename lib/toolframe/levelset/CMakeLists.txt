# The Chan-Vese level set (paper 1, Appendix A). OpenCV core in the header (cv::Mat in and out);
# only the stereo-tip detector includes it.
toolframe_add_library(levelset
  SOURCES chan_vese.cpp
  PUBLIC_DEPS opencv_core
  PRIVATE_DEPS opencv_imgproc)
