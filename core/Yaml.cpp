#include "core/Yaml.hpp"

#include <cmath>

#include "core/AtomicFile.hpp"
#include "core/Error.hpp"

namespace rangenav {

YAML::Node loadYamlString(const std::string& text, const std::string& where) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(where + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
}

YAML::Node loadYamlFile(const std::string& path) {
  const std::string text = readFile(path);
  YAML::Node n = loadYamlString(text, path);
  if (!n || n.IsNull()) throw ConfigError(path + ": empty YAML file");
  return n;
}

std::string yamlPlace(const std::string& file, const YAML::Node& node) {
  const auto m = node.Mark();
  if (m.line < 0) return file;
  return file + ":" + std::to_string(m.line + 1);
}

std::string yamlKey(const std::string& file, const YAML::Node& key) {
  if (key.IsScalar()) return key.Scalar();
  if (key.IsNull()) return "null";  // `? ` or `~: 1`, as yaml-cpp reads it
  throw ConfigError(yamlPlace(file, key) + ": expected a key name, found a " + (key.IsSequence() ? "list" : "map"));
}

YamlMap::YamlMap(const YAML::Node& node, std::string where) : node_(node), where_(std::move(where)) {
  if (!node_ || !node_.IsMap()) throw ConfigError(yamlPlace(where_, node_) + ": expected a map of keys");
}

bool YamlMap::has(const std::string& key) const { return static_cast<bool>(node_[key]); }

std::string YamlMap::place(const std::string& key) const {
  const YAML::Node n = node_[key];
  return (n ? yamlPlace(where_, n) : yamlPlace(where_, node_)) + ": key '" + key + "'";
}

YAML::Node YamlMap::at(const std::string& key) const {
  used_.insert(key);
  YAML::Node n = node_[key];
  if (!n) throw ConfigError(yamlPlace(where_, node_) + ": missing key '" + key + "'");
  return n;
}

YAML::Node YamlMap::getNode(const std::string& key) const { return at(key); }

namespace {
template <typename T>
T scalarAs(const YAML::Node& n, const std::string& place, const char* expected) {
  if (!n.IsScalar()) throw ConfigError(place + ": expected " + expected);
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    throw ConfigError(place + ": expected " + expected + ", got '" + n.Scalar() + "'");
  }
}
}  // namespace

double YamlMap::getDouble(const std::string& key) const {
  const double v = scalarAs<double>(at(key), place(key), "a number");
  if (!std::isfinite(v)) throw ConfigError(place(key) + ": expected a finite number");
  return v;
}
double YamlMap::getDouble(const std::string& key, double fallback) const {
  return has(key) ? getDouble(key) : (used_.insert(key), fallback);
}
int YamlMap::getInt(const std::string& key) const {
  const YAML::Node n = at(key);
  const double v = scalarAs<double>(n, place(key), "an integer");
  if (v != std::floor(v) || std::fabs(v) > 2e9) throw ConfigError(place(key) + ": expected an integer, got '" + n.Scalar() + "'");
  return static_cast<int>(v);
}
int YamlMap::getInt(const std::string& key, int fallback) const {
  return has(key) ? getInt(key) : (used_.insert(key), fallback);
}
std::string YamlMap::getString(const std::string& key) const {
  return scalarAs<std::string>(at(key), place(key), "a string");
}
std::string YamlMap::getString(const std::string& key, const std::string& fallback) const {
  return has(key) ? getString(key) : (used_.insert(key), fallback);
}

std::array<double, 3> YamlMap::getVec3(const std::string& key) const {
  const YAML::Node n = at(key);
  if (!n.IsSequence() || n.size() != 3) throw ConfigError(place(key) + ": expected a list of 3 numbers");
  std::array<double, 3> v{};
  for (std::size_t i = 0; i < 3; ++i) {
    v[i] = scalarAs<double>(n[i], place(key), "a list of 3 numbers");
    if (!std::isfinite(v[i])) throw ConfigError(place(key) + ": expected finite numbers");
  }
  return v;
}
std::array<double, 3> YamlMap::getVec3(const std::string& key, const std::array<double, 3>& fallback) const {
  return has(key) ? getVec3(key) : (used_.insert(key), fallback);
}
std::array<double, 2> YamlMap::getVec2(const std::string& key) const {
  const YAML::Node n = at(key);
  if (!n.IsSequence() || n.size() != 2) throw ConfigError(place(key) + ": expected a list of 2 numbers");
  std::array<double, 2> v{};
  for (std::size_t i = 0; i < 2; ++i) {
    v[i] = scalarAs<double>(n[i], place(key), "a list of 2 numbers");
    if (!std::isfinite(v[i])) throw ConfigError(place(key) + ": expected finite numbers");
  }
  return v;
}

void YamlMap::finish() const {
  for (const auto& kv : node_) {
    const std::string key = yamlKey(where_, kv.first);
    if (!used_.count(key))
      throw ConfigError(yamlPlace(where_, kv.first) + ": unknown key '" + key + "'");
  }
}

}  // namespace rangenav
