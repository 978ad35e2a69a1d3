rangenav_add_test(test_planning
  SOURCES test_map_io.cpp test_cspace.cpp test_cspace_kernels.cpp test_wavefront.cpp test_execution.cpp
  LIBS rangenav::planning)
