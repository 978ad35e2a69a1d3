#pragma once
/// \file Registry.hpp
/// The one explicit list of stage types (no static self-registration: a static library's linker
/// would drop unreferenced stage files). Adding a stage is one line in Registry.cpp.
#include <memory>
#include <string>
#include <vector>

#include "pipeline/Stage.hpp"

namespace rangenav {

struct StageEntry {
  std::string type;                     ///< e.g. "filters.median"
  std::unique_ptr<Stage> (*make)();     ///< factory
};

/// Every stage type, in the order `rangenav stages` lists them.
const std::vector<StageEntry>& stageRegistry();

/// A new stage of `type`; throws ConfigError listing the known types.
std::unique_ptr<Stage> createStage(const std::string& type);
bool isStageType(const std::string& type);

/// A stage type with its declared parameters.
struct StageDescription {
  StageInfo info;
  std::vector<ParamSpec> params;
};
std::vector<StageDescription> describeStages();

/// `rangenav stages --json`: [{type, description, inputs: {min, max}, params: [{name, type, unit,
/// default, help, count?}]}]; defaults typed (numbers, bools, strings, lists).
std::string stagesJson();
/// `rangenav stages`: a plain-text table, one block per stage.
std::string stagesTable();
/// `rangenav stages --markdown`: the stage reference of docs/pipeline.md, made from stagesJson()
/// (a test fails when the two differ; scripts/update-stage-docs.sh rewrites the section).
std::string stagesMarkdown();

}  // namespace rangenav
