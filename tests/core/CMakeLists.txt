rangenav_add_test(test_core
  SOURCES test_files.cpp
  LIBS rangenav::core)
