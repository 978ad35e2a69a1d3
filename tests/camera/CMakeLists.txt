rangenav_add_test(test_camera
  SOURCES test_scanner_model.cpp test_model_config.cpp test_table_cache.cpp
  LIBS rangenav::camera Threads::Threads)
