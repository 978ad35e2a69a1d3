add_library(rangenav_mapping
  MapIO.cpp VoxelGrid.cpp Projection.cpp)
add_library(rangenav::mapping ALIAS rangenav_mapping)
find_package(TBB REQUIRED)
target_link_libraries(rangenav_mapping PUBLIC rangenav::core PRIVATE TBB::tbb rangenav_warnings)
# The beam walks are the hot loop of scan insertion. No FP contraction: the AVX-512 walk and the
# scalar one must do the same double operations as traverseGridSegment.
set_source_files_properties(VoxelGrid.cpp PROPERTIES COMPILE_OPTIONS "-O3;-ffp-contract=off")
