rangenav_add_test(test_filters
  SOURCES test_plane_extraction.cpp test_plane_accuracy.cpp
  LIBS rangenav::filters rangenav::sim rangenav::calibration)
