# Paper 3's flap tracker and articulated-tool kinematics (docs/flap.md). PCL and assimp stay inside
# stages.cpp; the headers need Eigen only.
toolframe_add_library(articulation
  SOURCES eval.cpp flap.cpp records.cpp stages.cpp
  PUBLIC_DEPS toolframe::core toolframe::dataset nlohmann_json::nlohmann_json
  PRIVATE_DEPS opencv_core opencv_imgcodecs assimp::assimp ${PCL_FEATURES_LIBRARIES}
    ${PCL_SEARCH_LIBRARIES} ${PCL_KDTREE_LIBRARIES} ${PCL_COMMON_LIBRARIES})
target_include_directories(toolframe_articulation SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
