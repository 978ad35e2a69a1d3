#pragma once
/// \file Params.hpp
/// Self-describing stage parameters (PDAL's `args.add(...)`): a stage declares each parameter once
/// (name, type, unit, default, help), bound to a field of its config struct, so `rangenav stages`,
/// `stages --json`, parsing, type checking and unknown-key errors all come from that one line.
#include <array>
#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "core/Format.hpp"  // formatNumber: how defaults are shown ("0.05", "7", "inf")

namespace rangenav {

enum class ParamType { Int, Double, Bool, String, Numbers };
std::string toString(ParamType t);

/// One declared parameter.
struct ParamSpec {
  std::string name;
  ParamType type = ParamType::Double;
  std::string unit;            ///< "m", "deg", "px", "range units", "" when unitless
  std::string default_text;    ///< the default as it would be written in YAML
  std::string help;
  std::size_t count = 0;       ///< Numbers: how many (0 = a list of any length)
};

/// A parameter value as written in a pipeline file or on the command line (--set): a scalar or a
/// (flattened) list of scalars, with the place it came from.
struct RawParam {
  std::string key;
  bool is_list = false;
  std::string scalar;               ///< when !is_list
  std::vector<std::string> items;   ///< when is_list (nested lists flattened, e.g. a 4x4 matrix)
  std::string place;                ///< "file:line" (or "--set") for errors
};

/// Declares and then fills a stage's parameters. Errors are ConfigErrors of the form
/// "<place>: stage '<tag>' (<type>): key '<key>': <what was expected>".
class ParamSet {
public:
  /// `stage` is "stage 'tag' (type)"; `where` is the pipeline file for params without a place.
  ParamSet(std::string stage, std::string where);

  void add(const std::string& name, int& target, int def, const std::string& unit, const std::string& help);
  void add(const std::string& name, double& target, double def, const std::string& unit, const std::string& help);
  void add(const std::string& name, bool& target, bool def, const std::string& help);
  void add(const std::string& name, std::string& target, const std::string& def, const std::string& help);
  /// A list of `count` numbers (count 0 = any length); def may be empty (= not given).
  void add(const std::string& name, std::vector<double>& target, const std::vector<double>& def, std::size_t count,
           const std::string& unit, const std::string& help);

  const std::vector<ParamSpec>& specs() const { return specs_; }

  /// Fills every bound field from `raw` (defaults for the rest). Throws ConfigError for an unknown
  /// key (listing the known ones) or a value of the wrong type.
  void parse(const std::vector<RawParam>& raw);
  /// True when the pipeline (or --set) gave the key.
  bool given(const std::string& name) const { return given_.count(name) > 0; }
  /// A ConfigError for a bad value of `key`, with its place: use it in Stage::configure.
  [[nodiscard]] std::string error(const std::string& key, const std::string& what) const;

private:
  struct Binding {
    ParamSpec spec;
    void* target;
  };
  void declare(ParamSpec spec, void* target);
  std::string stage_, where_;
  std::vector<ParamSpec> specs_;
  std::vector<Binding> bindings_;
  std::map<std::string, std::string> given_;  // key -> place
};

}  // namespace rangenav
