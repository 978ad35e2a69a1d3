#pragma once
/// \file ModelConfig.hpp
/// Built-in parameter profiles (docs/camera-model.md §3) and the model YAML file, a public interface:
///   model: mirror | orthogonal | azimuth-elevation   (default mirror)
///   profile: perceptron5000-paper | segcomp-perceptron  (optional; fills in missing keys)
///   rows, cols, h_fov_deg, v_fov_deg, h_offset_deg, v_offset_deg, standoff_units,
///   range_unit_m, h1_m, h2_m, l_m, facet_slope_deg, nod_angle_deg, angle_step, range_bits
/// Without a profile every key but model and l_m (default -h2_m) must be given.
#include <string>
#include <vector>

#include "camera/ScannerModel.hpp"

namespace rangenav {

/// Names of the built-in profiles.
std::vector<std::string> profileNames();
bool isProfileName(const std::string& name);
/// The named profile; throws ConfigError listing the known ones.
ScannerParams profile(const std::string& name);

/// Parses model YAML text (`where` names the file in errors). Unknown keys and out-of-range
/// values are ConfigErrors naming the key and line.
ScannerParams parseModelYaml(const std::string& text, const std::string& where);
/// Loads a model YAML file.
ScannerParams loadModelFile(const std::string& path);
/// A file path or a built-in profile name (as the CLI's --model takes).
ScannerParams loadModel(const std::string& path_or_profile);

/// Model YAML text with every key written out (round-trips through parseModelYaml).
std::string modelToYaml(const ScannerParams& p);
/// Writes modelToYaml(p) to path atomically.
void saveModelFile(const ScannerParams& p, const std::string& path);

}  // namespace rangenav
