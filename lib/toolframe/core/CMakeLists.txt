configure_file(version.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/version.cpp @ONLY)
toolframe_add_library(core
  SOURCES allocator.cpp atomic_file.cpp error.cpp json.cpp numbers.cpp parallel.cpp progress.cpp rigid3.cpp rotation.cpp
          ${CMAKE_CURRENT_BINARY_DIR}/version.cpp
  PUBLIC_DEPS Eigen3::Eigen nlohmann_json::nlohmann_json)
