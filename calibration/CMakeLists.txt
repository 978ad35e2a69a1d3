add_library(rangenav_calibration
  RangeCalibration.cpp FovCalibration.cpp Refinement.cpp
  Manifest.cpp Report.cpp Csv.cpp TargetRefinement.cpp)
add_library(rangenav::calibration ALIAS rangenav_calibration)
target_link_libraries(rangenav_calibration PUBLIC rangenav::core rangenav::camera PRIVATE nlohmann_json::nlohmann_json rangenav_warnings)
