# toolframe_add_library(<module> SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# One module = one folder lib/toolframe/<module>/ = one target toolframe_<module> (alias toolframe::<module>).
# Headers are included as "toolframe/<module>/<header>.h".
function(toolframe_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
    -Wold-style-cast -Wcast-align -Woverloaded-virtual -Wimplicit-fallthrough)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_GREATER_EQUAL 12
     AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    # GCC 12 at -O3 reports a false -Wrestrict inside libstdc++ for `"literal" + std::string`
    # (GCC bugs 105329, 105651); seen in Release builds of atomic_file.cpp, stereo.cpp, tool_file.cpp.
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
  if(TOOLFRAME_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

function(toolframe_add_library module)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(target toolframe_${module})
  add_library(${target} STATIC ${ARG_SOURCES})
  add_library(toolframe::${module} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${module} POSITION_INDEPENDENT_CODE ON)
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/lib>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/lib>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  toolframe_warnings(${target})
  install(TARGETS ${target} EXPORT toolframeTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/toolframe/${module}
    FILES_MATCHING PATTERN "*.h")
endfunction()

# toolframe_add_test(<name> SOURCES ... DEPS ... [LABELS ...])
# A gtest executable registered with CTest (one CTest entry per executable keeps ctest fast to start).
function(toolframe_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    TOOLFRAME_SOURCE_DIR="${PROJECT_SOURCE_DIR}" TOOLFRAME_BINARY_DIR="${PROJECT_BINARY_DIR}")
  toolframe_warnings(${name})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "unit;${ARG_LABELS}" TIMEOUT 300)
endfunction()
