rangenav_add_test(test_filters
  SOURCES test_plane_extraction.cpp test_plane_accuracy.cpp test_organized_planes.cpp test_organized_planes_kernels.cpp
  LIBS rangenav::filters rangenav::sim rangenav::camera)
rangenav_add_test(test_cloud_filters
  SOURCES test_cloud_filters.cpp
  LIBS rangenav::filters pcl_common pcl_filters)
target_include_directories(test_cloud_filters SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(test_cloud_filters PRIVATE ${PCL_DEFINITIONS})
rangenav_add_test(test_range_filters
  SOURCES test_range_filters.cpp
  LIBS rangenav::filters pcl_common pcl_filters)
target_include_directories(test_range_filters SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(test_range_filters PRIVATE ${PCL_DEFINITIONS})
