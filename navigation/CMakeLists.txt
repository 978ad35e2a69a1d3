# rangenav_navigation: the closed-loop navigation simulator (robot, worlds, the sense-map-plan-move
# loop, the suite). Uses planning for the plans, sim for the images and the camera model.
add_library(rangenav_navigation Robot.cpp World.cpp Navigation.cpp NavigationSuite.cpp)
add_library(rangenav::navigation ALIAS rangenav_navigation)
target_link_libraries(rangenav_navigation
  PUBLIC rangenav::planning rangenav::sim rangenav::mapping Eigen3::Eigen
  PRIVATE rangenav_warnings)
