add_library(rangenav_calibration
  RangeCalibration.cpp FovCalibration.cpp Refinement.cpp
  Manifest.cpp Report.cpp Csv.cpp TargetRefinement.cpp CalibrationSteps.cpp CalibrationDataSet.cpp)
add_library(rangenav::calibration ALIAS rangenav_calibration)
find_package(OpenSSL REQUIRED)  # SHA-256 and base64 of the report (libcrypto)
target_link_libraries(rangenav_calibration PUBLIC rangenav::core rangenav::camera rangenav::sim PRIVATE nlohmann_json::nlohmann_json OpenSSL::Crypto rangenav_warnings)
