# rangenav_camera: the Perceptron 5000 camera models (forward and inverse maps; the paper's
# equations in camera/Equations.hpp), the built-in profiles and the model YAML file, and the
# lookup-table conversion of whole images. Plain C++ + Eigen (through core), no PCL.

# Embed the built-in profiles: configs/models/<name>.yaml is the one definition of profile <name>.
file(GLOB RANGENAV_PROFILE_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/configs/models/*.yaml)
list(SORT RANGENAV_PROFILE_FILES)
if(NOT RANGENAV_PROFILE_FILES)
  message(FATAL_ERROR "no built-in profiles in ${PROJECT_SOURCE_DIR}/configs/models")
endif()
set(RANGENAV_PROFILE_ENTRIES "")
foreach(profile_file ${RANGENAV_PROFILE_FILES})
  get_filename_component(profile ${profile_file} NAME_WE)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${profile_file})
  file(READ ${profile_file} profile_text)
  string(FIND "${profile_text}" ")rangenav_profile\"" bad_delimiter)
  if(NOT bad_delimiter EQUAL -1)
    message(FATAL_ERROR "${profile_file} contains the raw-string delimiter )rangenav_profile\"")
  endif()
  string(APPEND RANGENAV_PROFILE_ENTRIES
    "    {\"${profile}\", \"configs/models/${profile}.yaml\", R\"rangenav_profile(${profile_text})rangenav_profile\"},\n")
endforeach()
configure_file(BuiltinProfiles.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/BuiltinProfiles.cpp @ONLY)

add_library(rangenav_camera
  ScannerModel.cpp ModelConfig.cpp ConversionTable.cpp ${CMAKE_CURRENT_BINARY_DIR}/BuiltinProfiles.cpp)
add_library(rangenav::camera ALIAS rangenav_camera)
target_link_libraries(rangenav_camera PUBLIC rangenav::core Threads::Threads PRIVATE rangenav_warnings)
# The whole-image conversion loop is the hot path: let the compiler vectorize it.
set_source_files_properties(ConversionTable.cpp PROPERTIES COMPILE_OPTIONS "-O3")
