add_subdirectory(toolframe)
