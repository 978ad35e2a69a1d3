rangenav_add_test(test_core
  SOURCES test_format.cpp
  LIBS rangenav::core)
