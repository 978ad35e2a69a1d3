rangenav_add_test(test_io
  SOURCES test_usf_pgm.cpp test_pcd.cpp test_pcd_compressed.cpp test_cloud_formats.cpp test_io_limits.cpp
  LIBS rangenav::io pcl_common pcl_io nlohmann_json::nlohmann_json)
target_include_directories(test_io SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(test_io PRIVATE ${PCL_DEFINITIONS})
