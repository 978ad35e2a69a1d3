# rangenav_bench: one Google Benchmark binary. Run `make bench`; compare ratios within one run
# (the machine is shared: absolute times drift, ratios of benchmarks run side by side hold).
find_package(octomap REQUIRED)
add_executable(rangenav_bench convert_bench.cpp mapping_bench.cpp planning_bench.cpp frame_bench.cpp pipeline_bench.cpp)
target_link_libraries(rangenav_bench PRIVATE rangenav::camera rangenav::calibration rangenav::mapping rangenav::planning
  rangenav::pipeline rangenav::filters rangenav::io rangenav::sim
  ${OCTOMAP_LIBRARIES} benchmark::benchmark rangenav_warnings)
target_include_directories(rangenav_bench SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_include_directories(rangenav_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(rangenav_bench PRIVATE RANGENAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# rangenav_calibration_study: Monte Carlo study of the calibration's sigmas (minutes; not CTest).
# Run: build/bench/rangenav_calibration_study --cli build/apps/rangenav (docs/calibration.md).
add_executable(rangenav_calibration_study calibration_study.cpp)
target_link_libraries(rangenav_calibration_study PRIVATE rangenav::calibration rangenav::io CLI11::CLI11 rangenav_warnings)
target_include_directories(rangenav_calibration_study PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(rangenav_calibration_study rangenav)
