toolframe_add_library(tool SOURCES tool_file.cpp PUBLIC_DEPS toolframe::core)
