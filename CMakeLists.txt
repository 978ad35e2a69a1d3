cmake_minimum_required(VERSION 3.16)
project(rangenav C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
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
add_subdirectory(viz)
add_subdirectory(mapping)
add_subdirectory(planning)
add_subdirectory(pipeline)
add_subdirectory(apps)
add_subdirectory(tests)
if(RANGENAV_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
