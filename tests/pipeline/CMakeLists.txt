rangenav_add_test(test_pipeline
  SOURCES test_stages.cpp test_pipeline_files.cpp test_planes.cpp test_examples.cpp
  LIBS rangenav::pipeline rangenav::io rangenav::sim rangenav::calibration)
rangenav_add_test(test_readers_pcd
  SOURCES test_readers_pcd.cpp
  LIBS rangenav::pipeline pcl_common pcl_io)
target_include_directories(test_readers_pcd SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(test_readers_pcd PRIVATE ${PCL_DEFINITIONS})
rangenav_add_test(test_batch
  SOURCES test_batch.cpp
  LIBS rangenav::pipeline rangenav::io nlohmann_json::nlohmann_json)
