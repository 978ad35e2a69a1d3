rangenav_add_test(test_planning
  SOURCES test_cspace.cpp
  LIBS rangenav::planning)
