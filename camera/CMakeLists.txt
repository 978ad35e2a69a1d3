# rangenav_camera: the Perceptron 5000 camera models (forward and inverse maps; the paper's
# equations in camera/Equations.hpp), the built-in profiles and the model YAML file, and the
# lookup-table conversion of whole images. Plain C++ + Eigen (through core), no PCL.

# Embed the built-in profiles: configs/models/<name>.yaml is the one definition of profile <name>.
file(GLOB RANGENAV_PROFILE_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/configs/models/*.yaml)
list(SORT RANGENAV_PROFILE_FILES)
if(NOT RANGENAV_PROFILE_FILES)
  message(FATAL_ERROR "no built-in profiles in ${PROJECT_SOURCE_DIR}/configs/models")
endif()
rangenav_embed_yaml(RANGENAV_PROFILE_ENTRIES rangenav_profile ${RANGENAV_PROFILE_FILES})
configure_file(BuiltinProfiles.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/BuiltinProfiles.cpp @ONLY)

add_library(rangenav_camera
  ScannerModel.cpp ModelConfig.cpp ConversionTable.cpp ${CMAKE_CURRENT_BINARY_DIR}/BuiltinProfiles.cpp)
add_library(rangenav::camera ALIAS rangenav_camera)
target_link_libraries(rangenav_camera PUBLIC rangenav::core Threads::Threads PRIVATE rangenav_warnings)
# The whole-image conversion loop is the hot path: let the compiler vectorize it.
set_source_files_properties(ConversionTable.cpp PROPERTIES COMPILE_OPTIONS "-O3")
