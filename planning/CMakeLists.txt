add_library(rangenav_planning
  CSpace.cpp Wavefront.cpp Execution.cpp
  Robot.cpp World.cpp Navigation.cpp NavigationSuite.cpp)
add_library(rangenav::planning ALIAS rangenav_planning)
target_link_libraries(rangenav_planning PUBLIC rangenav::mapping rangenav::sim rangenav::camera Eigen3::Eigen PRIVATE rangenav_warnings)
# Hot loops (distance transforms, visibility, wavefront): -O3 lets GCC vectorise the plain
# int16 / uint8 loops. Portable flags only (no -march: see the top-level CMakeLists.txt).
set_source_files_properties(CSpace.cpp Wavefront.cpp PROPERTIES COMPILE_OPTIONS "-O3")
