add_library(rangenav_calibration
  ScannerModel.cpp ModelConfig.cpp ConversionTable.cpp
  RangeCalibration.cpp FovCalibration.cpp Refinement.cpp
  Manifest.cpp Report.cpp Csv.cpp TargetRefinement.cpp CalibrationSteps.cpp)
add_library(rangenav::calibration ALIAS rangenav_calibration)
find_package(OpenSSL REQUIRED)  # SHA-256 and base64 of the report (libcrypto)
target_link_libraries(rangenav_calibration PUBLIC rangenav::core PRIVATE nlohmann_json::nlohmann_json OpenSSL::Crypto rangenav_warnings)
# The whole-image conversion loop is the hot path: let the compiler vectorize it.
set_source_files_properties(ConversionTable.cpp PROPERTIES COMPILE_OPTIONS "-O3")
