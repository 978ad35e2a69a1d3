# rangenav_pipeline: stages (declared parameters, configure/process/finish), the registry, pipeline
# files and runPipeline. PCL-free: the PCL work is in rangenav_filters.
# Every stages_*.cpp holds built-in stages (listed once in Registry.cpp): a new file is picked up.
file(GLOB RANGENAV_STAGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/stages_*.cpp)
add_library(rangenav_pipeline Params.cpp Pipeline.cpp Registry.cpp Batch.cpp ${RANGENAV_STAGE_SOURCES})
add_library(rangenav::pipeline ALIAS rangenav_pipeline)
target_link_libraries(rangenav_pipeline
  PUBLIC rangenav::core rangenav::camera rangenav::filters rangenav::mapping nlohmann_json::nlohmann_json
  PRIVATE rangenav::io rangenav::sim rangenav::planning rangenav::viz rangenav_warnings)
find_package(TBB REQUIRED)
# xxHash (Debian libxxhash-dev): the batch records' checksums. Linked, not inlined
# (XXH_INLINE_ALL): inlined, XXH3 took minutes to compile under the sanitizers.
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
find_library(XXHASH_LIBRARY xxhash REQUIRED)
target_include_directories(rangenav_pipeline PRIVATE ${XXHASH_INCLUDE_DIR})
target_link_libraries(rangenav_pipeline PRIVATE ${XXHASH_LIBRARY})
target_link_libraries(rangenav_pipeline PRIVATE TBB::tbb)
