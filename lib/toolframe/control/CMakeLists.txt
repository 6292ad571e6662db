# The control runtime: Eigen and the tool-file reader only (docs/control.md).
toolframe_add_library(control SOURCES arm.cpp prioritized.cpp springs.cpp tactile_map.cpp
  tactile_servo.cpp tasks.cpp tool_chain.cpp
  PUBLIC_DEPS toolframe::tool)
