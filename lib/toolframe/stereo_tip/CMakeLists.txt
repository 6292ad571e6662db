# Paper 1's stereo drill-bit detector (docs/stereo-tip.md). OpenCV stays out of detector.h.
toolframe_add_library(stereo_tip
  SOURCES detector.cpp eval.cpp fuse.cpp records.cpp stages.cpp
  PUBLIC_DEPS toolframe::core toolframe::dataset nlohmann_json::nlohmann_json
  PRIVATE_DEPS toolframe::camera toolframe::levelset opencv_calib3d opencv_imgproc opencv_imgcodecs)
