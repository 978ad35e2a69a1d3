rangenav_add_test(test_calibration_model
  SOURCES test_scanner_model.cpp test_model_config.cpp
  LIBS rangenav::calibration)
