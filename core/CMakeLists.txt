add_library(rangenav_core
  AtomicFile.cpp Cloud.cpp Geometry.cpp Interrupt.cpp Paths.cpp RangeImage.cpp Yaml.cpp)
add_library(rangenav::core ALIAS rangenav_core)
target_include_directories(rangenav_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rangenav_core PUBLIC Eigen3::Eigen yaml-cpp PRIVATE rangenav_warnings)
