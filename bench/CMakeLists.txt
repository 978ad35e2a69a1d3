# rangenav_bench: one Google Benchmark binary. Run `make bench`; compare ratios within one run
# (the machine is shared: absolute times drift, ratios of benchmarks run side by side hold).
find_package(octomap REQUIRED)
add_executable(rangenav_bench convert_bench.cpp mapping_bench.cpp planning_bench.cpp)
target_link_libraries(rangenav_bench PRIVATE rangenav::camera rangenav::mapping rangenav::planning
  ${OCTOMAP_LIBRARIES} benchmark::benchmark rangenav_warnings)
target_include_directories(rangenav_bench SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_include_directories(rangenav_bench PRIVATE ${PROJECT_SOURCE_DIR})
