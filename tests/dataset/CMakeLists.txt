toolframe_add_test(toolframe_dataset_test
  SOURCES manifest_test.cpp loader_test.cpp
  DEPS toolframe::dataset opencv_imgcodecs)

# The JSON Schemas accept every dataset the reader accepts (samples, default) and reject known-bad ones.
set(schema_dir ${PROJECT_SOURCE_DIR}/datasets/schema)
set(samples ${PROJECT_SOURCE_DIR}/datasets/third_party/contract-samples)
add_test(NAME toolframe_dataset_schema
  COMMAND ${TOOLFRAME_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/check_schema.py ${schema_dir}/dataset.schema.json
    ${samples}/stereo-tsukuba/dataset.json ${samples}/mono-chessboard/dataset.json
    ${samples}/rgbd-table-mug/dataset.json ${PROJECT_SOURCE_DIR}/datasets/default/dataset.json
    ${PROJECT_SOURCE_DIR}/datasets/third_party/middlebury/dataset.json
    ${PROJECT_SOURCE_DIR}/datasets/motion-drill-demo/dataset.json ${PROJECT_SOURCE_DIR}/datasets/flap-demo/dataset.json)
add_test(NAME toolframe_truth_schema
  COMMAND ${TOOLFRAME_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/check_schema.py ${schema_dir}/truth.schema.json
    ${PROJECT_SOURCE_DIR}/datasets/default/truth.json ${PROJECT_SOURCE_DIR}/datasets/third_party/middlebury/truth.json
    ${PROJECT_SOURCE_DIR}/datasets/motion-drill-demo/truth.json ${PROJECT_SOURCE_DIR}/datasets/flap-demo/truth.json)
add_test(NAME toolframe_dataset_schema_rejects
  COMMAND ${TOOLFRAME_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/check_schema.py --expect-invalid ${schema_dir}/dataset.schema.json
    ${CMAKE_CURRENT_SOURCE_DIR}/schema-invalid/no-format.json
    ${CMAKE_CURRENT_SOURCE_DIR}/schema-invalid/absolute-path.json
    ${CMAKE_CURRENT_SOURCE_DIR}/schema-invalid/matrix-15.json
    ${CMAKE_CURRENT_SOURCE_DIR}/schema-invalid/rgbd-no-intrinsics.json)
add_test(NAME toolframe_truth_schema_rejects
  COMMAND ${TOOLFRAME_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/check_schema.py --expect-invalid ${schema_dir}/truth.schema.json
    ${CMAKE_CURRENT_SOURCE_DIR}/schema-invalid/truth-visible-without-tip.json)
set_tests_properties(toolframe_dataset_schema toolframe_truth_schema toolframe_dataset_schema_rejects
  toolframe_truth_schema_rejects PROPERTIES LABELS "schema" TIMEOUT 60)
