#pragma once
/// \file BuiltinProfiles.hpp
/// Private to rangenav_camera: the built-in profiles, embedded at build time from
/// configs/models/*.yaml (camera/CMakeLists.txt generates BuiltinProfiles.cpp from
/// BuiltinProfiles.cpp.in). Those files are the one definition of every profile.
#include <cstddef>

namespace rangenav::camera_detail {

struct BuiltinProfileText {
  const char* name;  ///< profile name, the file's stem, e.g. "perceptron5000-paper"
  const char* file;  ///< source file, relative to the repository root (named in errors)
  const char* text;  ///< the model YAML, verbatim
};

extern const BuiltinProfileText kBuiltinProfiles[];
extern const std::size_t kBuiltinProfileCount;

}  // namespace rangenav::camera_detail
