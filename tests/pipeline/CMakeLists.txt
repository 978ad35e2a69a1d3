rangenav_add_test(test_pipeline
  SOURCES test_stages.cpp test_pipeline_files.cpp test_planes.cpp test_examples.cpp test_stage_limits.cpp test_data_flow.cpp
  LIBS rangenav::pipeline rangenav::io rangenav::sim rangenav::camera)
rangenav_add_test(test_readers_pcd
  SOURCES test_readers_pcd.cpp
  LIBS rangenav::pipeline pcl_common pcl_io)
target_include_directories(test_readers_pcd SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(test_readers_pcd PRIVATE ${PCL_DEFINITIONS})
rangenav_add_test(test_pipeline_cli
  SOURCES test_pipeline_cli.cpp
  LIBS rangenav::core rangenav::io rangenav::sim rangenav::camera nlohmann_json::nlohmann_json)
target_compile_definitions(test_pipeline_cli PRIVATE RANGENAV_CLI="$<TARGET_FILE:rangenav>")
add_dependencies(test_pipeline_cli rangenav)
rangenav_add_test(test_batch
  SOURCES test_batch.cpp test_batch_cli.cpp test_batch_hardening.cpp
  LIBS rangenav::pipeline rangenav::io nlohmann_json::nlohmann_json)
target_compile_definitions(test_batch PRIVATE RANGENAV_CLI="$<TARGET_FILE:rangenav>")
add_dependencies(test_batch rangenav)
rangenav_add_test(test_stages_mapping
  SOURCES test_stages_mapping.cpp
  LIBS rangenav::pipeline rangenav::io rangenav::sim rangenav::camera rangenav::calibration rangenav::mapping rangenav::planning)
rangenav_add_test(test_stage_docs
  SOURCES test_stage_docs.cpp
  LIBS rangenav::pipeline nlohmann_json::nlohmann_json)
