rangenav_add_test(test_sim
  SOURCES test_scene.cpp test_simulator.cpp
  LIBS rangenav::sim)
