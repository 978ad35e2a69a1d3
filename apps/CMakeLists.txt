add_executable(rangenav main.cpp cmd_io.cpp cmd_demo.cpp cmd_targets.cpp cmd_navigate.cpp cmd_calibrate.cpp cmd_render.cpp cmd_pipeline.cpp cmd_batch.cpp)
target_link_libraries(rangenav PRIVATE rangenav::sim rangenav::io rangenav::filters rangenav::camera rangenav::calibration rangenav::pipeline rangenav::planning rangenav::viz
  CLI11::CLI11 nlohmann_json::nlohmann_json rangenav_warnings)
