add_library(rangenav_planning
  CSpace.cpp Wavefront.cpp Execution.cpp
  Robot.cpp World.cpp Navigation.cpp NavigationSuite.cpp)
add_library(rangenav::planning ALIAS rangenav_planning)
target_link_libraries(rangenav_planning PUBLIC rangenav::mapping rangenav::sim rangenav::calibration Eigen3::Eigen PRIVATE rangenav_warnings)
