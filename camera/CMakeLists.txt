# rangenav_camera: the Perceptron 5000 camera models (forward and inverse maps), the built-in
# profiles and the model YAML file, and the lookup-table conversion of whole images.
# Plain C++ + Eigen (through core), no PCL.
add_library(rangenav_camera
  ScannerModel.cpp ModelConfig.cpp ConversionTable.cpp)
add_library(rangenav::camera ALIAS rangenav_camera)
target_link_libraries(rangenav_camera PUBLIC rangenav::core PRIVATE rangenav_warnings)
# The whole-image conversion loop is the hot path: let the compiler vectorize it.
set_source_files_properties(ConversionTable.cpp PROPERTIES COMPILE_OPTIONS "-O3")
