add_library(rangenav_filters PlaneExtraction.cpp CloudFilters.cpp RangeFilters.cpp OrganizedPlanes.cpp OrganizedPlanesPcl.cpp)
add_library(rangenav::filters ALIAS rangenav_filters)
target_link_libraries(rangenav_filters PUBLIC rangenav::core rangenav::io
  PRIVATE pcl_common pcl_io pcl_sample_consensus pcl_segmentation pcl_filters pcl_features pcl_search pcl_kdtree
  rangenav_warnings)
target_include_directories(rangenav_filters SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(rangenav_filters PRIVATE ${PCL_DEFINITIONS})
# The organized plane kernel repeats PCL's float steps: no contraction into FMA.
set_source_files_properties(OrganizedPlanes.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
