add_executable(rangenav main.cpp Console.cpp cmd_io.cpp cmd_demo.cpp cmd_targets.cpp cmd_navigate.cpp cmd_calibrate.cpp cmd_render.cpp cmd_pipeline.cpp cmd_batch.cpp Signals.cpp)
target_link_libraries(rangenav PRIVATE rangenav::sim rangenav::io rangenav::filters rangenav::calibration rangenav::pipeline rangenav::planning rangenav::navigation rangenav::viz
  CLI11::CLI11 nlohmann_json::nlohmann_json rangenav_warnings)
install(TARGETS rangenav RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
