# Google Benchmark binaries: run by hand (scripts/bench.sh), never as tests.
find_package(benchmark REQUIRED)
add_executable(toolframe_dataset_bench dataset_bench.cpp)
target_link_libraries(toolframe_dataset_bench PRIVATE toolframe::dataset benchmark::benchmark)
target_compile_definitions(toolframe_dataset_bench PRIVATE TOOLFRAME_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
toolframe_warnings(toolframe_dataset_bench)
