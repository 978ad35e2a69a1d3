rangenav_add_test(test_cli
  SOURCES test_cli.cpp
  LIBS rangenav::core nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli PRIVATE RANGENAV_CLI="$<TARGET_FILE:rangenav>")
add_dependencies(test_cli rangenav)

rangenav_add_test(test_calibrate_cli
  SOURCES test_calibrate_cli.cpp test_calibrate_hardening.cpp
  LIBS rangenav::calibration nlohmann_json::nlohmann_json)
target_compile_definitions(test_calibrate_cli PRIVATE RANGENAV_CLI="$<TARGET_FILE:rangenav>")
add_dependencies(test_calibrate_cli rangenav)

rangenav_add_test(test_cli_formats
  SOURCES test_cli_formats.cpp
  LIBS rangenav::core nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli_formats PRIVATE RANGENAV_CLI="$<TARGET_FILE:rangenav>")
add_dependencies(test_cli_formats rangenav)

# `cmake --install` into a temporary prefix, then navigate-suite and demo from another folder.
add_test(NAME Install.RunsFromAnotherFolder
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(Install.RunsFromAnotherFolder PROPERTIES TIMEOUT 600)

# --json on every verb (the same numbers as the text), info --stats, progress and --quiet.
rangenav_add_test(test_cli_json
  SOURCES test_cli_json.cpp
  LIBS rangenav::io nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli_json PRIVATE RANGENAV_CLI="$<TARGET_FILE:rangenav>")
add_dependencies(test_cli_json rangenav)
