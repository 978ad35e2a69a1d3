#pragma once
/// \file Yaml.hpp
/// Strict reading of YAML maps: every key read is recorded, and finish() rejects the rest.
/// Errors name the file, the line and the key, and say what was expected.
#include <yaml-cpp/yaml.h>

#include <array>
#include <set>
#include <string>
#include <vector>

namespace rangenav {

/// Loads a YAML file; throws ConfigError naming the file (and line) on a missing file or bad syntax.
YAML::Node loadYamlFile(const std::string& path);
/// Parses YAML text; `where` names its origin in errors.
YAML::Node loadYamlString(const std::string& text, const std::string& where);

/// "file:line" of a node (1-based line), or just `file` when the node has no mark.
std::string yamlPlace(const std::string& file, const YAML::Node& node);

/// The text of a map key: a scalar (a null key, `? ` or `~`, reads as "null", as in yaml-cpp).
/// A key that is a list or a map (`? [a, b]: 1`, `{a: 1}: 2`) throws ConfigError
/// "file:line: expected a key name, found a list"; yaml-cpp's own conversion would throw
/// YAML::TypedBadConversion, which the CLI reports as an internal error.
std::string yamlKey(const std::string& file, const YAML::Node& key);

class YamlMap {
public:
  /// `where` names the file (and section) for error messages; the node must be a map.
  YamlMap(const YAML::Node& node, std::string where);

  bool has(const std::string& key) const;
  const YAML::Node& node() const { return node_; }
  const std::string& where() const { return where_; }

  double getDouble(const std::string& key) const;
  double getDouble(const std::string& key, double fallback) const;
  int getInt(const std::string& key) const;
  int getInt(const std::string& key, int fallback) const;
  std::string getString(const std::string& key) const;
  std::string getString(const std::string& key, const std::string& fallback) const;
  std::array<double, 3> getVec3(const std::string& key) const;
  std::array<double, 3> getVec3(const std::string& key, const std::array<double, 3>& fallback) const;
  std::array<double, 2> getVec2(const std::string& key) const;
  YAML::Node getNode(const std::string& key) const;  ///< marks the key used; throws if missing

  /// Marks a key as known without reading it.
  void accept(const std::string& key) const { used_.insert(key); }
  /// Throws ConfigError naming the first key that was never read.
  void finish() const;

  /// Error prefix "file:line: key 'k'".
  std::string place(const std::string& key) const;

private:
  YAML::Node at(const std::string& key) const;
  YAML::Node node_;
  std::string where_;
  mutable std::set<std::string> used_;
};

}  // namespace rangenav
