# Every third-party dependency is found here, once. Modules link the imported targets.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
if(TOOLFRAME_CONTROL_ONLY)
  if(TOOLFRAME_BUILD_TESTS)
    find_package(GTest REQUIRED)
  endif()
  return()
endif()
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d video videoio)
# PCL for PCD reading (dataset/cloud.cpp) and normals (articulation/stages.cpp); its headers stay there.
find_package(PCL 1.12 REQUIRED COMPONENTS common io features search kdtree)
# Ceres for the maximum-likelihood tip (tip_estimation); its headers stay in that module's .cpp.
if(NOT TOOLFRAME_FUZZ)
  find_package(Ceres 2 REQUIRED)
endif()
# Rendering: assimp for meshes, Mesa's OSMesa for an offscreen OpenGL 3.3 core context.
find_package(assimp 5 REQUIRED)
find_library(OSMESA_LIBRARY NAMES OSMesa REQUIRED)
# Controller formats: XML (URDF, Staubli) and YAML (ROS 2); private to the formats module.
find_package(tinyxml2 REQUIRED)
find_package(yaml-cpp REQUIRED)
if(NOT TOOLFRAME_FUZZ)
  find_package(CLI11 REQUIRED)
endif()
if(TOOLFRAME_BUILD_TESTS AND NOT TOOLFRAME_FUZZ)
  find_package(GTest REQUIRED)
endif()
# The Python of the scripts and script tests: Debian's (scripts/setup.sh installs its numpy,
# matplotlib and jsonschema), not whatever python3 comes first on PATH.
find_program(TOOLFRAME_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT TOOLFRAME_PYTHON)
  find_program(TOOLFRAME_PYTHON NAMES python3 REQUIRED)
endif()
