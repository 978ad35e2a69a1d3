#include "pipeline/Registry.hpp"

#include <nlohmann/json.hpp>

#include <sstream>

#include "core/Error.hpp"
#include "core/Json.hpp"

namespace rangenav {

// The built-in stages, one line each: the type name and the factory its stages_*.cpp file defines
// (`std::unique_ptr<Stage> rangenav::stages::FACTORY()`). A new stage is one source file
// pipeline/stages_NAME.cpp (CMake picks it up) plus one line here.
#define RANGENAV_BUILTIN_STAGES(X)                 \
  X("readers.range", makeRangeReader)              \
  X("readers.pcd", makePcdReader)                  \
  X("filters.median", makeMedian)                  \
  X("filters.range_gate", makeRangeGate)           \
  X("filters.project", makeProject)                \
  X("filters.voxel", makeVoxel)                    \
  X("filters.outliers", makeOutliers)              \
  X("filters.crop", makeCrop)                      \
  X("filters.transform", makeTransform)            \
  X("filters.planes", makePlanes)                  \
  X("writers.pcd", makePcdWriter)                  \
  X("writers.summary", makeSummaryWriter)          \
  X("writers.snapshot", makeSnapshotWriter)        \
  X("mapping.occupancy", makeOccupancy)            \
  X("planning.plan", makePlan)                     \
  X("writers.grid", makeGridWriter)

namespace stages {
#define RANGENAV_DECLARE_STAGE(type, factory) std::unique_ptr<Stage> factory();
RANGENAV_BUILTIN_STAGES(RANGENAV_DECLARE_STAGE)
#undef RANGENAV_DECLARE_STAGE
}  // namespace stages

const std::vector<StageEntry>& stageRegistry() {
#define RANGENAV_STAGE_ENTRY(type, factory) {type, &stages::factory},
  static const std::vector<StageEntry> registry = {RANGENAV_BUILTIN_STAGES(RANGENAV_STAGE_ENTRY)};
#undef RANGENAV_STAGE_ENTRY
  return registry;
}

bool isStageType(const std::string& type) {
  for (const auto& e : stageRegistry())
    if (e.type == type) return true;
  return false;
}

std::unique_ptr<Stage> createStage(const std::string& type) {
  std::string known;
  for (const auto& e : stageRegistry()) {
    if (e.type == type) {
      auto s = e.make();
      s->setTag(type);
      return s;
    }
    known += (known.empty() ? "" : ", ") + e.type;
  }
  throw ConfigError("unknown stage type '" + type + "' (known: " + known + ")");
}

std::vector<StageDescription> describeStages() {
  std::vector<StageDescription> out;
  for (const auto& e : stageRegistry()) {
    auto s = e.make();
    ParamSet ps("stage '" + e.type + "' (" + e.type + ")", "");
    s->declare(ps);
    out.push_back(StageDescription{s->info(), ps.specs()});
  }
  return out;
}

namespace {
nlohmann::json typedDefault(const ParamSpec& p) {
  switch (p.type) {
    case ParamType::Int: return std::stoll(p.default_text);
    case ParamType::Double:
      if (p.default_text == "inf" || p.default_text == "-inf") return p.default_text;
      return std::stod(p.default_text);
    case ParamType::Bool: return p.default_text == "true";
    case ParamType::String: return p.default_text;
    case ParamType::Numbers: return nlohmann::json::parse(p.default_text);
  }
  return nullptr;
}
}  // namespace

std::string stagesJson() {
  nlohmann::json all = nlohmann::json::array();
  for (const auto& d : describeStages()) {
    nlohmann::json params = nlohmann::json::array();
    for (const auto& p : d.params) {
      nlohmann::json j = {{"name", p.name}, {"type", toString(p.type)}, {"unit", p.unit},
                          {"default", typedDefault(p)}, {"help", p.help}};
      if (p.type == ParamType::Numbers) j["count"] = p.count;
      params.push_back(std::move(j));
    }
    all.push_back({{"type", d.info.type},
                   {"description", d.info.description},
                   {"inputs", {{"min", d.info.min_inputs}, {"max", d.info.max_inputs}}},
                   {"params", std::move(params)}});
  }
  return dumpJson(all);
}

std::string stagesTable() {
  std::ostringstream s;
  for (const auto& d : describeStages()) {
    s << d.info.type << "  -  " << d.info.description << "\n";
    for (const auto& p : d.params) {
      std::string type = toString(p.type);
      if (p.type == ParamType::Numbers && p.count) type += "[" + std::to_string(p.count) + "]";
      const std::string unit = p.unit.empty() ? "" : " [" + p.unit + "]";
      const std::string def = p.default_text.empty() ? "\"\"" : p.default_text;
      s << "    " << p.name << " (" << type << unit << ", default " << def << "): " << p.help << "\n";
    }
    s << "\n";
  }
  return s.str();
}

namespace {
// A table cell: pipes escaped, newlines flattened.
std::string cell(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|') out += "\\|";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out;
}
std::string defaultText(const nlohmann::json& d) {
  if (d.is_string()) return d.get<std::string>().empty() ? "\"\"" : d.get<std::string>();
  return dumpJson(d, -1);
}
}  // namespace

std::string stagesMarkdown() {
  const nlohmann::json all = nlohmann::json::parse(stagesJson());
  std::ostringstream s;
  s << "| stage | inputs | does |\n|---|---|---|\n";
  for (const auto& st : all) {
    const int lo = st["inputs"]["min"].get<int>(), hi = st["inputs"]["max"].get<int>();
    const std::string inputs = lo == hi ? std::to_string(lo)
                               : hi < 0  ? std::to_string(lo) + " or more"
                                         : std::to_string(lo) + "-" + std::to_string(hi);
    s << "| [" << st["type"].get<std::string>() << "](#" << st["type"].get<std::string>() << ") | " << inputs
      << " | " << cell(st["description"].get<std::string>()) << " |\n";
  }
  for (const auto& st : all) {
    const std::string type = st["type"].get<std::string>();
    s << "\n<a id=\"" << type << "\"></a>\n### " << type << "\n\n" << st["description"].get<std::string>() << "\n\n";
    if (st["params"].empty()) {
      s << "No parameters.\n";
      continue;
    }
    s << "| parameter | type | unit | default | help |\n|---|---|---|---|---|\n";
    for (const auto& p : st["params"]) {
      std::string t = p["type"].get<std::string>();
      if (p.contains("count") && p["count"].get<int>() > 0) t += "[" + std::to_string(p["count"].get<int>()) + "]";
      s << "| `" << p["name"].get<std::string>() << "` | " << t << " | " << cell(p["unit"].get<std::string>()) << " | `"
        << cell(defaultText(p["default"])) << "` | " << cell(p["help"].get<std::string>()) << " |\n";
    }
  }
  return s.str();
}

}  // namespace rangenav
