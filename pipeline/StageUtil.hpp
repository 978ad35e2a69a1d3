#pragma once
/// \file StageUtil.hpp
/// Helpers shared by the built-in stages (internal to rangenav_pipeline).
#include <Eigen/Geometry>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "camera/ScannerModel.hpp"
#include "pipeline/Stage.hpp"

namespace rangenav::stages {

/// The first input (the framework guarantees the declared input count).
inline const PipelineData& firstInput(const std::vector<DataPtr>& inputs) { return *inputs.front(); }

/// The output to build from the input: a copy of its PipelineData that shares the input's image,
/// cloud, grid and planes (core/Shared.hpp); the stage replaces what it changes.
inline std::shared_ptr<PipelineData> copyOf(const PipelineData& in) { return std::make_shared<PipelineData>(in); }

/// The input's range image; InputError when it has none.
const RangeImage& requireImage(const PipelineData& in);
/// The input's cloud; InputError when it has none (e.g. no filters.project after readers.range).
const OrganizedCloud& requireCloud(const PipelineData& in);

/// The model a stage's `model` parameter names (a file or built-in profile), parsed and validated
/// once, at configure; `as` (if not "") overrides its kind. nullopt when `model` is "" (the stage
/// then takes the model the data carries). ConfigError naming the key for a bad model or kind.
std::optional<ScannerParams> configureModel(const ParamSet& ps, const std::string& model, const std::string& as);

/// The scanner model for one input: `configured` (from configureModel) when set, else the one the
/// data carries with `as` applied; InputError when there is neither.
ScannerParams resolveModel(const std::optional<ScannerParams>& configured, const std::string& as, const PipelineData& in);

/// T_world_sensor from position_m [m] + rpy_deg [deg] (R = Rz(yaw) Ry(pitch) Rx(roll), as in
/// scene files), or from a row-major 4x4 matrix when `matrix` is not empty (a rigid transform:
/// last row [0, 0, 0, 1], a rotation block). ConfigError(err(key, what)) for non-finite numbers
/// or a matrix that is not rigid; `err` names the key's place (ParamSet::error or a pose file).
Eigen::Isometry3d poseFrom(const std::vector<double>& position_m, const std::vector<double>& rpy_deg, const std::vector<double>& matrix,
                           const std::function<std::string(const std::string&, const std::string&)>& err);

}  // namespace rangenav::stages
