find_library(MUJOCO_LIBRARY NAMES mujoco REQUIRED)
toolframe_add_test(toolframe_control_adapters_test SOURCES adapters_test.cpp
  DEPS toolframe::control_kdl toolframe::sim ${MUJOCO_LIBRARY})
# robots/ is generated: the committed URDF and MJCF are what scripts/make_robot_models.py writes.
add_test(NAME toolframe_robot_models_current
  COMMAND ${TOOLFRAME_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/make_robot_models.py --check)
set_tests_properties(toolframe_robot_models_current PROPERTIES LABELS "unit;schema" TIMEOUT 60)
