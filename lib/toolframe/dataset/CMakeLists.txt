# PCL stays private: only cloud.cpp includes it; the public headers need Eigen and OpenCV core.
toolframe_add_library(dataset
  SOURCES cloud.cpp dataset.cpp hand.cpp images.cpp manifest.cpp summary.cpp truth.cpp validate.cpp
  PUBLIC_DEPS toolframe::core toolframe::camera opencv_core
  PRIVATE_DEPS opencv_imgcodecs ${PCL_IO_LIBRARIES} ${PCL_COMMON_LIBRARIES})
target_include_directories(toolframe_dataset SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
