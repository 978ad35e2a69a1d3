find_package(GTest REQUIRED)
include(GoogleTest)

# rangenav_add_test(NAME SOURCES... LIBS ...): one GoogleTest binary, each test registered with CTest.
function(rangenav_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main rangenav_warnings)
  target_compile_definitions(${name} PRIVATE RANGENAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "RANGENAV_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

rangenav_add_test(test_calibration_model
  SOURCES calibration/test_scanner_model.cpp calibration/test_model_config.cpp
  LIBS rangenav::calibration)
