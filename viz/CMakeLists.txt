# rangenav_viz: headless VTK snapshots (clouds, grids, safe maps) and report charts. VTK stays in
# the .cpp files; the public headers are VTK- and PCL-free. VTK here is X11/GLX only, so
# Display.cpp starts a private Xvfb when DISPLAY is unset.
find_package(VTK REQUIRED COMPONENTS
  CommonCore CommonDataModel CommonColor RenderingCore RenderingOpenGL2 RenderingAnnotation
  RenderingFreeType RenderingContext2D RenderingContextOpenGL2 ChartsCore ViewsContext2D IOImage
  FiltersSources FiltersGeometry RenderingUI)
find_package(X11 REQUIRED)

add_library(rangenav_viz Display.cpp VtkDetail.cpp Render.cpp Charts.cpp CloudFile.cpp)
add_library(rangenav::viz ALIAS rangenav_viz)
target_link_libraries(rangenav_viz
  PUBLIC rangenav::core rangenav::mapping rangenav::planning
  PRIVATE rangenav::io ${VTK_LIBRARIES} X11::X11 pcl_common pcl_io rangenav_warnings)
target_include_directories(rangenav_viz SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(rangenav_viz PRIVATE ${PCL_DEFINITIONS})
vtk_module_autoinit(TARGETS rangenav_viz MODULES
  VTK::RenderingOpenGL2 VTK::RenderingFreeType VTK::RenderingContextOpenGL2 VTK::RenderingUI)
