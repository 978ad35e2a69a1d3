# test_viz runs without DISPLAY: every test relies on ensureDisplay() starting a private Xvfb
# (xvfb-run is not needed as the ctest command).
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel IOImage)
rangenav_add_test(test_viz
  SOURCES test_viz.cpp
  LIBS rangenav::viz rangenav::io VTK::CommonCore VTK::CommonDataModel VTK::IOImage X11::X11)
target_compile_definitions(test_viz PRIVATE RANGENAV_CLI="$<TARGET_FILE:rangenav>")
add_dependencies(test_viz rangenav)
