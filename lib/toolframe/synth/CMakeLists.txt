# Synthetic recorded datasets with exact ground truth (toolframe synth).
toolframe_add_library(synth
  SOURCES demos.cpp flap_depth.cpp motion_tip.cpp scene_parts.cpp sensor.cpp stereo_tip.cpp
  PUBLIC_DEPS toolframe::core
  PRIVATE_DEPS toolframe::camera toolframe::render opencv_calib3d opencv_imgcodecs opencv_imgproc
               nlohmann_json::nlohmann_json)
target_compile_definitions(toolframe_synth PRIVATE TOOLFRAME_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
