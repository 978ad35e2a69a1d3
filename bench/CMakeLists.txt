# rangenav_bench: one Google Benchmark binary. Run `make bench`; compare ratios within one run.
set(RANGENAV_BENCH_SOURCES convert_bench.cpp)
set(RANGENAV_BENCH_LIBS rangenav::calibration)
add_executable(rangenav_bench ${RANGENAV_BENCH_SOURCES})
target_link_libraries(rangenav_bench PRIVATE ${RANGENAV_BENCH_LIBS} benchmark::benchmark rangenav_warnings)
