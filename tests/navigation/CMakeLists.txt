rangenav_add_test(test_navigation
  SOURCES test_navigation.cpp test_navigation_world.cpp test_navigation_cli.cpp test_navigation_hardening.cpp
  LIBS rangenav::navigation nlohmann_json::nlohmann_json)
target_compile_definitions(test_navigation PRIVATE RANGENAV_CLI="$<TARGET_FILE:rangenav>")
add_dependencies(test_navigation rangenav)
