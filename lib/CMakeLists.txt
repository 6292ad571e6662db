# Modules, low to high (docs/architecture.md). A module may use only modules listed before it.
add_subdirectory(toolframe/core)
add_subdirectory(toolframe/camera)
add_subdirectory(toolframe/tool)
add_subdirectory(toolframe/dataset)
if(NOT TOOLFRAME_FUZZ)
  add_subdirectory(toolframe/cli)
endif()
