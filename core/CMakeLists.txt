add_library(rangenav_core
  AtomicFile.cpp Cloud.cpp DataDir.cpp Format.cpp Geometry.cpp Interrupt.cpp Limits.cpp Memory.cpp Paths.cpp RangeImage.cpp
  Yaml.cpp)
add_library(rangenav::core ALIAS rangenav_core)
target_include_directories(rangenav_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rangenav_core PUBLIC Eigen3::Eigen yaml-cpp PRIVATE rangenav_warnings)
# Installed data folder, the last place core/DataDir.cpp looks (after $RANGENAV_DATA_DIR and
# <exe>/../share/rangenav).
set_source_files_properties(DataDir.cpp PROPERTIES COMPILE_DEFINITIONS
  "RANGENAV_INSTALL_DATA_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/rangenav\"")
