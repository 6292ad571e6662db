# The URDF adapter of the control runtime (KDL); not part of the Eigen-only core.
find_package(orocos_kdl REQUIRED)
find_library(KDL_PARSER_LIBRARY NAMES kdl_parser REQUIRED)
toolframe_add_library(control_kdl SOURCES kdl_arm.cpp
  PUBLIC_DEPS toolframe::control
  PRIVATE_DEPS ${orocos_kdl_LIBRARIES} ${KDL_PARSER_LIBRARY} tinyxml2::tinyxml2)
target_include_directories(toolframe_control_kdl SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
