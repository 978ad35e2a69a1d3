#pragma once
/// \file BuiltinScenes.hpp
/// Private to rangenav_sim: the built-in scene YAML files, embedded at build time from
/// configs/scenes/*.yaml (sim/CMakeLists.txt generates BuiltinScenes.cpp from BuiltinScenes.cpp.in).
#include <cstddef>

namespace rangenav::sim_detail {

struct BuiltinSceneText {
  const char* name;  ///< built-in name, e.g. "calibration-room"
  const char* file;  ///< source file, relative to the repository root (named in errors)
  const char* text;  ///< the YAML, verbatim
};

extern const BuiltinSceneText kBuiltinScenes[];
extern const std::size_t kBuiltinSceneCount;

}  // namespace rangenav::sim_detail
