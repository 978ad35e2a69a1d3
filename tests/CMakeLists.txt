find_package(GTest REQUIRED)
include(GoogleTest)

# rangenav_add_test(NAME SOURCES... LIBS ...): one GoogleTest binary, each test registered with CTest.
function(rangenav_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main rangenav_warnings)
  target_compile_definitions(${name} PRIVATE RANGENAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120
    PROPERTIES ENVIRONMENT "RANGENAV_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

# One folder of tests per library; each folder's CMakeLists.txt is owned by that library's authors.
foreach(dir core camera calibration sim io filters mapping planning viz navigation pipeline apps)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
