# toolframe sim: closed-loop checks of the control runtime in MuJoCo (docs/sim.md).
find_library(MUJOCO_LIBRARY NAMES mujoco REQUIRED)
toolframe_add_library(sim SOURCES arm_loop.cpp contact.cpp flip.cpp mujoco_arm.cpp pencil.cpp reach.cpp scene.cpp servo.cpp
  PUBLIC_DEPS toolframe::control
  PRIVATE_DEPS toolframe::tactile toolframe::articulation ${MUJOCO_LIBRARY})
target_compile_definitions(toolframe_sim PRIVATE TOOLFRAME_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
