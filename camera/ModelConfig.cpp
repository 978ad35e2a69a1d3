#include "camera/ModelConfig.hpp"

#include <cstdio>
#include <sstream>
#include <sys/stat.h>

#include "camera/BuiltinProfiles.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Geometry.hpp"
#include "core/Yaml.hpp"

namespace rangenav {

namespace {

/// "a, b or c"
std::string profileList() {
  const std::vector<std::string> names = profileNames();
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) out += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  return out;
}

/// Every built-in profile, parsed and validated once (the first time one is asked for).
const std::vector<ScannerParams>& builtinProfiles() {
  static const std::vector<ScannerParams> parsed = [] {
    std::vector<ScannerParams> out;
    for (std::size_t i = 0; i < camera_detail::kBuiltinProfileCount; ++i) {
      const camera_detail::BuiltinProfileText& t = camera_detail::kBuiltinProfiles[i];
      // A profile gives every key itself (one starting from another would recurse into this list).
      if (loadYamlString(t.text, t.file)["profile"])
        throw ConfigError(std::string(t.file) + ": a built-in profile must not name a profile");
      ScannerParams p = parseModelYaml(t.text, t.file);
      p.profile = t.name;
      out.push_back(p);
    }
    return out;
  }();
  return parsed;
}

}  // namespace

std::vector<std::string> profileNames() {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < camera_detail::kBuiltinProfileCount; ++i) out.emplace_back(camera_detail::kBuiltinProfiles[i].name);
  return out;
}

bool isProfileName(const std::string& name) {
  for (const auto& n : profileNames())
    if (n == name) return true;
  return false;
}

ScannerParams profile(const std::string& name) {
  for (const ScannerParams& p : builtinProfiles())
    if (p.profile == name) return p;
  throw ConfigError("unknown scanner profile '" + name + "' (expected " + profileList() + ")");
}

ScannerParams parseModelYaml(const std::string& text, const std::string& where) {
  const YAML::Node root = loadYamlString(text, where);
  if (!root || root.IsNull()) throw ConfigError(where + ": empty model file");
  YamlMap m(root, where);
  const bool has_profile = m.has("profile");
  ScannerParams p;
  if (has_profile) {
    const std::string name = m.getString("profile");
    if (!isProfileName(name))
      throw ConfigError(m.place("profile") + ": unknown profile '" + name +
                        "' (expected " + profileList() + ")");
    p = profile(name);
  }
  auto num = [&](const char* key, double current) {
    if (!has_profile && !m.has(key)) return m.getDouble(key);  // throws "missing key"
    return m.getDouble(key, current);
  };
  auto integer = [&](const char* key, int current) {
    if (!has_profile && !m.has(key)) return m.getInt(key);
    return m.getInt(key, current);
  };
  p.model = modelKindFromString(m.getString("model", "mirror"), m.place("model"));
  p.rows = integer("rows", p.rows);
  p.cols = integer("cols", p.cols);
  p.h_fov_rad = deg2rad(num("h_fov_deg", rad2deg(p.h_fov_rad)));
  p.v_fov_rad = deg2rad(num("v_fov_deg", rad2deg(p.v_fov_rad)));
  p.h_offset_rad = deg2rad(num("h_offset_deg", rad2deg(p.h_offset_rad)));
  p.v_offset_rad = deg2rad(num("v_offset_deg", rad2deg(p.v_offset_rad)));
  p.standoff_units = num("standoff_units", p.standoff_units);
  p.range_unit_m = num("range_unit_m", p.range_unit_m);
  p.h1_m = num("h1_m", p.h1_m);
  p.h2_m = num("h2_m", p.h2_m);
  // l defaults to -h2 (paper footnote 2) when neither the file nor a profile gives it.
  p.l_m = m.has("l_m") ? m.getDouble("l_m") : (has_profile ? p.l_m : -p.h2_m);
  m.accept("l_m");
  p.facet_slope_rad = deg2rad(num("facet_slope_deg", rad2deg(p.facet_slope_rad)));
  p.nod_angle_rad = deg2rad(num("nod_angle_deg", rad2deg(p.nod_angle_rad)));
  if (!has_profile && !m.has("angle_step")) m.getString("angle_step");  // throws "missing key"
  p.angle_step = angleStepFromString(m.getString("angle_step", toString(p.angle_step)), m.place("angle_step"));
  p.range_bits = integer("range_bits", p.range_bits);
  m.finish();
  validate(p, where);
  return p;
}

ScannerParams loadModelFile(const std::string& path) { return parseModelYaml(readFile(path), path); }

ScannerParams loadModel(const std::string& path_or_profile) {
  struct stat st {};
  if (::stat(path_or_profile.c_str(), &st) != 0 && isProfileName(path_or_profile)) return profile(path_or_profile);
  if (::stat(path_or_profile.c_str(), &st) != 0)
    throw ConfigError(path_or_profile + ": no such model file or built-in profile (profiles: " + profileList() + ")");
  return loadModelFile(path_or_profile);
}

std::string modelToYaml(const ScannerParams& p) {
  std::ostringstream o;
  o.precision(17);
  o << "# rangenav scanner model (keys: camera/ModelConfig.hpp)\n";
  o << "model: " << toString(p.model) << "\n";
  if (!p.profile.empty()) o << "profile: " << p.profile << "\n";
  o << "rows: " << p.rows << "\n"
    << "cols: " << p.cols << "\n"
    << "h_fov_deg: " << rad2deg(p.h_fov_rad) << "\n"
    << "v_fov_deg: " << rad2deg(p.v_fov_rad) << "\n"
    << "h_offset_deg: " << rad2deg(p.h_offset_rad) << "\n"
    << "v_offset_deg: " << rad2deg(p.v_offset_rad) << "\n"
    << "standoff_units: " << p.standoff_units << "\n"
    << "range_unit_m: " << p.range_unit_m << "\n"
    << "h1_m: " << p.h1_m << "\n"
    << "h2_m: " << p.h2_m << "\n"
    << "l_m: " << p.l_m << "\n"
    << "facet_slope_deg: " << rad2deg(p.facet_slope_rad) << "\n"
    << "nod_angle_deg: " << rad2deg(p.nod_angle_rad) << "\n"
    << "angle_step: " << toString(p.angle_step) << "\n"
    << "range_bits: " << p.range_bits << "\n";
  return o.str();
}

void saveModelFile(const ScannerParams& p, const std::string& path) { writeFileAtomically(path, modelToYaml(p)); }

}  // namespace rangenav
