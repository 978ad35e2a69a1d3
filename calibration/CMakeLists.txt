add_library(rangenav_calibration
  ScannerModel.cpp ModelConfig.cpp ConversionTable.cpp
  RangeCalibration.cpp FovCalibration.cpp Refinement.cpp)
add_library(rangenav::calibration ALIAS rangenav_calibration)
target_link_libraries(rangenav_calibration PUBLIC rangenav::core PRIVATE rangenav_warnings)
