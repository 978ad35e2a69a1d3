cmake_minimum_required(VERSION 3.16)
project(rangenav VERSION 0.3.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
include(GNUInstallDirs)
include(${PROJECT_SOURCE_DIR}/cmake/EmbedYaml.cmake)
# ccache (scripts/install-deps.sh installs it) makes rebuilds cheap, also from a fresh clone (the
# Makefile sets CCACHE_BASEDIR so that paths inside the cache are relative to the checkout).
find_program(RANGENAV_CCACHE ccache)
if(RANGENAV_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_C_COMPILER_LAUNCHER ${RANGENAV_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${RANGENAV_CCACHE})
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# Never -march=native: Debian's PCL is built without it and crashes on Eigen alignment.
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")

option(RANGENAV_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RANGENAV_BUILD_BENCH "Build the Google Benchmark binary" ON)
# libFuzzer targets (fuzz/): clang only, in a build dir of their own (make fuzz). Every library
# gets coverage instrumentation and ASan + UBSan; apps, tests and benchmarks are not built.
option(RANGENAV_FUZZ "Build the libFuzzer targets in fuzz/ (clang)" OFF)
if(RANGENAV_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined)
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)  # as for RANGENAV_SANITIZE, below
  add_link_options(-fsanitize=address,undefined)
  set(RANGENAV_BUILD_BENCH OFF)
endif()
if(RANGENAV_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # Eigen turns off "malloc is already aligned" when __SANITIZE_ADDRESS__ is defined and then
  # frees through its hand-made aligned allocator, which reads a header Debian's (non-ASan)
  # libpcl never wrote: a PCL cloud allocated inside libpcl_io and freed in our code is a
  # heap-buffer-overflow. glibc malloc on x86-64 is 16-byte aligned, so say so, as libpcl assumes.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings for our own code only (added per target through this interface library).
add_library(rangenav_warnings INTERFACE)
target_compile_options(rangenav_warnings INTERFACE -Wall -Wextra)

find_package(Threads REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PCL REQUIRED COMPONENTS common io filters sample_consensus segmentation kdtree search features)

enable_testing()

add_subdirectory(core)
add_subdirectory(camera)
add_subdirectory(calibration)
add_subdirectory(sim)
add_subdirectory(io)
add_subdirectory(filters)
add_subdirectory(mapping)
add_subdirectory(planning)
add_subdirectory(viz)
add_subdirectory(navigation)
add_subdirectory(pipeline)
if(RANGENAV_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()
add_subdirectory(apps)
add_subdirectory(tests)

# Installed layout: bin/rangenav and the configs in share/rangenav/ (core/DataDir.hpp finds them
# there, and in <build>/share/rangenav, which this target keeps in step with configs/).
set(RANGENAV_DATA_SUBDIRS models scenes worlds pipelines robots calibration)
set(RANGENAV_BUILD_DATA_DIR ${CMAKE_BINARY_DIR}/share/rangenav)
set(rangenav_data_copy_commands "")
foreach(sub ${RANGENAV_DATA_SUBDIRS})
  list(APPEND rangenav_data_copy_commands COMMAND ${CMAKE_COMMAND} -E copy_directory
       ${PROJECT_SOURCE_DIR}/configs/${sub} ${RANGENAV_BUILD_DATA_DIR}/${sub})
  install(DIRECTORY configs/${sub} DESTINATION ${CMAKE_INSTALL_DATADIR}/rangenav)
endforeach()
add_custom_target(rangenav_data ALL ${rangenav_data_copy_commands}
  COMMENT "Copying configs/ to ${RANGENAV_BUILD_DATA_DIR}")
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})

# `cpack -G DEB` (or `make package` in the build folder): a Debian package of the above.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME rangenav)
set(CPACK_PACKAGE_VENDOR "rangenav developers")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Calibrated point clouds, occupancy maps and plans from scanning laser range cameras")
set(CPACK_PACKAGE_CONTACT "rangenav developers <maintainers@users.noreply.example>")
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
include(CPack)
if(RANGENAV_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
