rangenav_add_test(test_core
  SOURCES test_format.cpp test_files.cpp
  LIBS rangenav::core)
