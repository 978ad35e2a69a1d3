#include "pipeline/Params.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "core/Error.hpp"

namespace rangenav {

std::string toString(ParamType t) {
  switch (t) {
    case ParamType::Int: return "int";
    case ParamType::Double: return "number";
    case ParamType::Bool: return "bool";
    case ParamType::String: return "string";
    case ParamType::Numbers: return "numbers";
  }
  return "?";
}

namespace {

bool parseDouble(const std::string& s, double& v) {
  if (s.empty()) return false;
  if (s == "inf" || s == ".inf" || s == "+inf" || s == "+.inf") { v = HUGE_VAL; return true; }
  if (s == "-inf" || s == "-.inf") { v = -HUGE_VAL; return true; }
  char* end = nullptr;
  errno = 0;
  v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && errno == 0 && std::isfinite(v);
}

bool parseInt(const std::string& s, int& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(s.c_str(), &end, 10);
  if (end != s.c_str() + s.size() || errno != 0 || x < -2000000000LL || x > 2000000000LL) return false;
  v = static_cast<int>(x);
  return true;
}

std::string listText(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + formatNumber(v[i]);
  return s + "]";
}

}  // namespace

ParamSet::ParamSet(std::string stage, std::string where) : stage_(std::move(stage)), where_(std::move(where)) {}

void ParamSet::declare(ParamSpec spec, void* target) {
  for (const auto& s : specs_)
    if (s.name == spec.name) throw Error(stage_ + ": parameter '" + spec.name + "' declared twice");
  specs_.push_back(spec);
  bindings_.push_back(Binding{std::move(spec), target});
}

void ParamSet::add(const std::string& name, int& target, int def, const std::string& unit, const std::string& help) {
  target = def;
  declare(ParamSpec{name, ParamType::Int, unit, std::to_string(def), help, 0}, &target);
}
void ParamSet::add(const std::string& name, double& target, double def, const std::string& unit, const std::string& help) {
  target = def;
  declare(ParamSpec{name, ParamType::Double, unit, formatNumber(def), help, 0}, &target);
}
void ParamSet::add(const std::string& name, bool& target, bool def, const std::string& help) {
  target = def;
  declare(ParamSpec{name, ParamType::Bool, "", def ? "true" : "false", help, 0}, &target);
}
void ParamSet::add(const std::string& name, std::string& target, const std::string& def, const std::string& help) {
  target = def;
  declare(ParamSpec{name, ParamType::String, "", def, help, 0}, &target);
}
void ParamSet::add(const std::string& name, std::vector<double>& target, const std::vector<double>& def,
                   std::size_t count, const std::string& unit, const std::string& help) {
  target = def;
  declare(ParamSpec{name, ParamType::Numbers, unit, listText(def), help, count}, &target);
}

std::string ParamSet::error(const std::string& key, const std::string& what) const {
  const auto it = given_.find(key);
  const std::string place = it != given_.end() ? it->second : where_;
  return place + ": " + stage_ + ": key '" + key + "': " + what;
}

void ParamSet::parse(const std::vector<RawParam>& raw) {
  for (const RawParam& r : raw) {
    const Binding* b = nullptr;
    for (const auto& x : bindings_)
      if (x.spec.name == r.key) b = &x;
    if (!b) {
      std::string known;
      for (const auto& s : specs_) known += (known.empty() ? "" : ", ") + s.name;
      throw ConfigError(r.place + ": " + stage_ + ": unknown key '" + r.key + "' (known: " +
                        (known.empty() ? "none" : known) + ")");
    }
    given_[r.key] = r.place;
    const ParamSpec& s = b->spec;
    const auto bad = [&](const std::string& expected) {
      const std::string got = r.is_list ? "a list" : "'" + r.scalar + "'";
      return ConfigError(error(r.key, "expected " + expected + ", got " + got));
    };
    if (s.type != ParamType::Numbers && r.is_list) throw bad(s.type == ParamType::Int ? "an integer" : s.type == ParamType::Bool ? "true or false" : s.type == ParamType::String ? "a string" : "a number");
    switch (s.type) {
      case ParamType::Int:
        if (!parseInt(r.scalar, *static_cast<int*>(b->target))) throw bad("an integer");
        break;
      case ParamType::Double:
        if (!parseDouble(r.scalar, *static_cast<double*>(b->target))) throw bad("a number");
        break;
      case ParamType::Bool:
        if (r.scalar == "true" || r.scalar == "True" || r.scalar == "TRUE") *static_cast<bool*>(b->target) = true;
        else if (r.scalar == "false" || r.scalar == "False" || r.scalar == "FALSE") *static_cast<bool*>(b->target) = false;
        else throw bad("true or false");
        break;
      case ParamType::String:
        *static_cast<std::string*>(b->target) = r.scalar;
        break;
      case ParamType::Numbers: {
        const std::string expected = s.count ? "a list of " + std::to_string(s.count) + " numbers" : "a list of numbers";
        if (!r.is_list) throw bad(expected);
        if (s.count && r.items.size() != s.count) throw ConfigError(error(r.key, "expected " + expected + ", got " + std::to_string(r.items.size())));
        std::vector<double> v(r.items.size());
        for (std::size_t i = 0; i < v.size(); ++i)
          if (!parseDouble(r.items[i], v[i]) || !std::isfinite(v[i])) throw ConfigError(error(r.key, "expected " + expected + ", got '" + r.items[i] + "'"));
        *static_cast<std::vector<double>*>(b->target) = std::move(v);
        break;
      }
    }
  }
}

}  // namespace rangenav
