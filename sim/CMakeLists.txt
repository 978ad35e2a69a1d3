# rangenav_sim: the scanner simulator (scenes of analytic primitives, ray casting through any
# ScannerModel). Plain C++ + Eigen + yaml-cpp, no PCL.

# Embed the built-in scenes: configs/scenes/<name>.yaml is the one source of truth.
set(RANGENAV_BUILTIN_SCENES calibration-room flat-target target-board validation-boxes)
set(RANGENAV_SCENE_FILES "")
foreach(scene ${RANGENAV_BUILTIN_SCENES})
  list(APPEND RANGENAV_SCENE_FILES ${PROJECT_SOURCE_DIR}/configs/scenes/${scene}.yaml)
endforeach()
rangenav_embed_yaml(RANGENAV_SCENE_ENTRIES rangenav_scene ${RANGENAV_SCENE_FILES})
configure_file(BuiltinScenes.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/BuiltinScenes.cpp @ONLY)

add_library(rangenav_sim
  Scene.cpp Simulator.cpp ${CMAKE_CURRENT_BINARY_DIR}/BuiltinScenes.cpp)
add_library(rangenav::sim ALIAS rangenav_sim)
target_link_libraries(rangenav_sim PUBLIC rangenav::camera PRIVATE rangenav_warnings)
