# Paper 2's edge-motion tip detector (docs/motion-tip.md). OpenCV stays out of detector.h.
toolframe_add_library(motion_tip
  SOURCES detector.cpp eval.cpp records.cpp stages.cpp tracker.cpp
  PUBLIC_DEPS toolframe::core toolframe::dataset nlohmann_json::nlohmann_json
  PRIVATE_DEPS toolframe::camera opencv_imgproc opencv_imgcodecs opencv_video)
