add_library(rangenav_mapping
  MapIO.cpp VoxelGrid.cpp Projection.cpp)
add_library(rangenav::mapping ALIAS rangenav_mapping)
target_link_libraries(rangenav_mapping PUBLIC rangenav::core PRIVATE rangenav_warnings)
