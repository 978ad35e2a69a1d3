# rangenav_sim: the scanner simulator (scenes of analytic primitives, ray casting through any
# ScannerModel). Plain C++ + Eigen + yaml-cpp, no PCL.

# Embed the built-in scenes: configs/scenes/<name>.yaml is the one source of truth.
set(RANGENAV_BUILTIN_SCENES calibration-room flat-target target-board validation-boxes)
set(RANGENAV_SCENE_ENTRIES "")
foreach(scene ${RANGENAV_BUILTIN_SCENES})
  set(scene_file ${PROJECT_SOURCE_DIR}/configs/scenes/${scene}.yaml)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${scene_file})
  file(READ ${scene_file} scene_text)
  string(FIND "${scene_text}" ")rangenav_scene\"" bad_delimiter)
  if(NOT bad_delimiter EQUAL -1)
    message(FATAL_ERROR "${scene_file} contains the raw-string delimiter )rangenav_scene\"")
  endif()
  string(APPEND RANGENAV_SCENE_ENTRIES
    "    {\"${scene}\", \"configs/scenes/${scene}.yaml\", R\"rangenav_scene(${scene_text})rangenav_scene\"},\n")
endforeach()
configure_file(BuiltinScenes.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/BuiltinScenes.cpp @ONLY)

add_library(rangenav_sim
  Scene.cpp Simulator.cpp CalibrationDataSet.cpp ${CMAKE_CURRENT_BINARY_DIR}/BuiltinScenes.cpp)
add_library(rangenav::sim ALIAS rangenav_sim)
target_link_libraries(rangenav_sim PUBLIC rangenav::camera rangenav::calibration PRIVATE rangenav_warnings)
