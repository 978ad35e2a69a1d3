add_library(rangenav_calibration
  ScannerModel.cpp ModelConfig.cpp ConversionTable.cpp
  RangeCalibration.cpp FovCalibration.cpp Refinement.cpp
  Manifest.cpp Report.cpp Csv.cpp TargetRefinement.cpp)
add_library(rangenav::calibration ALIAS rangenav_calibration)
target_link_libraries(rangenav_calibration PUBLIC rangenav::core PRIVATE nlohmann_json::nlohmann_json rangenav_warnings)
# The whole-image conversion loop is the hot path: let the compiler vectorize it.
set_source_files_properties(ConversionTable.cpp PROPERTIES COMPILE_OPTIONS "-O3")
