# rangenav_io: range image (USF, PCD, PGM) and cloud (PCD, PLY, XYZ) files. PCL stays inside the .cpp files.
add_library(rangenav_io
  Detail.cpp RangeIO.cpp UsfIO.cpp PgmIO.cpp PcdIO.cpp CloudFile.cpp Describe.cpp)
add_library(rangenav::io ALIAS rangenav_io)
target_link_libraries(rangenav_io
  PUBLIC rangenav::core
  PRIVATE pcl_common pcl_io nlohmann_json::nlohmann_json rangenav_warnings)
target_include_directories(rangenav_io SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(rangenav_io PRIVATE ${PCL_DEFINITIONS})
