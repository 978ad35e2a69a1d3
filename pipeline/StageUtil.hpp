#pragma once
/// \file StageUtil.hpp
/// Helpers shared by the built-in stages (internal to rangenav_pipeline).
#include <Eigen/Geometry>

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "camera/ScannerModel.hpp"
#include "pipeline/Stage.hpp"

namespace rangenav::stages {

/// The first input (the framework guarantees the declared input count).
inline const PipelineData& firstInput(const std::vector<DataPtr>& inputs) { return *inputs.front(); }

/// A mutable copy of the input to build the output from.
inline std::shared_ptr<PipelineData> copyOf(const PipelineData& in) { return std::make_shared<PipelineData>(in); }

/// The input's range image; InputError when it has none.
const RangeImage& requireImage(const PipelineData& in);
/// The input's cloud; InputError when it has none (e.g. no filters.project after readers.range).
const OrganizedCloud& requireCloud(const PipelineData& in);

/// The scanner model: `model` (a file or built-in profile) when given, else the one the data
/// carries; `as` overrides the kind. InputError when neither names a model.
ScannerParams resolveModel(const std::string& model, const std::string& as, const PipelineData& in);

/// ConfigError text unless `model` is "" or loads; `as` is "" or a model kind.
void checkModelParams(const ParamSet& ps, const std::string& model, const std::string& as);

/// T_world_sensor from position_m [m] + rpy_deg [deg] (R = Rz(yaw) Ry(pitch) Rx(roll), as in
/// scene files), or from a row-major 4x4 matrix when `matrix` is not empty (a rigid transform:
/// last row [0, 0, 0, 1], a rotation block). ConfigError(err(key, what)) for non-finite numbers
/// or a matrix that is not rigid; `err` names the key's place (ParamSet::error or a pose file).
Eigen::Isometry3d poseFrom(const std::vector<double>& position_m, const std::vector<double>& rpy_deg, const std::vector<double>& matrix,
                           const std::function<std::string(const std::string&, const std::string&)>& err);

}  // namespace rangenav::stages
