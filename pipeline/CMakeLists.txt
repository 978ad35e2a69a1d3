# rangenav_pipeline: stages (declared parameters, configure/process/finish), the registry, pipeline
# files and runPipeline. PCL-free: the PCL work is in rangenav_filters.
add_library(rangenav_pipeline
  Params.cpp Pipeline.cpp Registry.cpp
  stages_readers.cpp stages_range.cpp stages_cloud.cpp stages_planes.cpp stages_writers.cpp stages_mapping.cpp stages_snapshot.cpp
  Batch.cpp)
add_library(rangenav::pipeline ALIAS rangenav_pipeline)
target_link_libraries(rangenav_pipeline
  PUBLIC rangenav::core rangenav::camera rangenav::filters rangenav::mapping nlohmann_json::nlohmann_json
  PRIVATE rangenav::io rangenav::sim rangenav::planning rangenav::viz rangenav_warnings)
find_package(TBB REQUIRED)
target_link_libraries(rangenav_pipeline PRIVATE TBB::tbb)
