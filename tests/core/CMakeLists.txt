rangenav_add_test(test_core
  SOURCES test_format.cpp test_files.cpp test_core_hardening.cpp test_shared.cpp
  LIBS rangenav::core nlohmann_json::nlohmann_json)
