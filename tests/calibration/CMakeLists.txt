rangenav_add_test(test_calibration_fit
  SOURCES test_fit_range.cpp test_fit_fov.cpp test_fit_refine.cpp test_fit_montecarlo.cpp
  LIBS rangenav::calibration)
rangenav_add_test(test_targets
  SOURCES test_targets.cpp
  LIBS rangenav::calibration rangenav::sim nlohmann_json::nlohmann_json)
target_compile_definitions(test_targets PRIVATE RANGENAV_CLI="$<TARGET_FILE:rangenav>")
add_dependencies(test_targets rangenav)
rangenav_add_test(test_calibration_manifest
  SOURCES test_manifest.cpp
  LIBS rangenav::calibration)
rangenav_add_test(test_calibration_report
  SOURCES test_report.cpp
  LIBS rangenav::calibration nlohmann_json::nlohmann_json)
rangenav_add_test(test_calibration_dataset
  SOURCES test_dataset.cpp
  LIBS rangenav::calibration)
