add_executable(toolframe main.cpp)
target_link_libraries(toolframe PRIVATE toolframe::cli)
toolframe_warnings(toolframe)
install(TARGETS toolframe EXPORT toolframeTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
