cmake_minimum_required(VERSION 3.25)
# C is required: Debian's PCL/VTK config asks for MPI_C.
project(toolframe VERSION 0.1.0 DESCRIPTION "Tool-in-hand perception and calibration" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TOOLFRAME_WERROR "Treat warnings as errors (on in CI)" OFF)
option(TOOLFRAME_BUILD_TESTS "Build the unit and end-to-end tests" ON)
option(TOOLFRAME_FUZZ "Build only the libFuzzer targets (needs clang)" OFF)
option(TOOLFRAME_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
# The control runtime alone (core, tool, control and their tests), with Eigen and nlohmann-json as
# the only dependencies: what a robot controller embeds (docs/control.md).
option(TOOLFRAME_CONTROL_ONLY "Build only the control runtime and its tests" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
include(ToolframeHelpers)
include(ToolframeDependencies)

if(TOOLFRAME_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TOOLFRAME_FUZZ needs clang (configure with the 'fuzz' preset)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(TOOLFRAME_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

if(TOOLFRAME_BUILD_TESTS OR TOOLFRAME_FUZZ)
  enable_testing()
endif()

add_subdirectory(lib)
if(NOT TOOLFRAME_FUZZ AND NOT TOOLFRAME_CONTROL_ONLY)
  add_subdirectory(apps)
endif()
if(TOOLFRAME_BUILD_TESTS OR TOOLFRAME_FUZZ)
  add_subdirectory(tests)
endif()

# The installed, exported package: find_package(toolframe) gives toolframe::<module>.
include(CMakePackageConfigHelpers)
install(EXPORT toolframeTargets NAMESPACE toolframe:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/toolframe)
configure_package_config_file(cmake/toolframeConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/toolframeConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/toolframe)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/toolframeConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/toolframeConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/toolframeConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/toolframe)
