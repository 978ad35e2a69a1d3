find_package(octomap REQUIRED)
rangenav_add_test(test_mapping
  SOURCES test_voxel_traversal.cpp test_voxel_grid.cpp test_voxel_insert_reference.cpp test_projection.cpp
    test_octomap_compare.cpp test_map_limits.cpp
  LIBS rangenav::mapping rangenav::camera rangenav::calibration ${OCTOMAP_LIBRARIES})
target_include_directories(test_mapping SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
