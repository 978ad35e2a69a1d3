rangenav_add_test(test_camera
  SOURCES test_scanner_model.cpp test_model_config.cpp
  LIBS rangenav::camera)
