#pragma once
/// \file CalibrationSteps.hpp
/// The steps of `calibrate range`, `calibrate refine` (manifest-driven) and `calibrate fov`: from a parsed
/// calibration manifest to the step's result and its JSON report. Images are read through a
/// reader the caller supplies (the CLI passes io/'s), so this library stays free of file formats.
///   - range: the images grouped into plane positions by equal z_m, the range fit (paper 2.3.1),
///     alternating with the FOV step when the manifest names targets;
///   - refine: targets and plane images, a measured z_m used only where the range step's report
///     (`range_report:`) accepted it (inlier distance, image centre median within 2 units of that
///     distance's most consistent median), the manifest's `hold:` parameters listed as held.
/// Errors: DegenerateError prefixed "MANIFEST: degenerate data: ", ConfigError/InputError naming
/// file:line:column.
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "calibration/Manifest.hpp"
#include "calibration/RangeCalibration.hpp"
#include "calibration/Refinement.hpp"
#include "core/RangeImage.hpp"

namespace rangenav {

/// Reads the image `file` named at `place` ("manifest:line:column") and checks it has the size of
/// `model`; throws InputError starting with `place`.
using ManifestImageReader =
    std::function<RangeImage(const std::string& file, const std::string& place, const ScannerParams& model)>;

struct RangeStepResult {
  ScannerParams params;                       ///< the model the step writes
  RangeCalibrationResult range;               ///< the range fit (of the last round when alternating)
  std::optional<AlternatingResult> alternation;  ///< when the manifest names targets
  std::size_t images = 0, distances = 0, targets = 0;
  std::map<std::string, double> sigmas;       ///< display units (deg, range units, m) by parameter name
  std::string report_json;                    ///< rangeReportJson
};

/// `calibrate range` of manifest `m`.
RangeStepResult runRangeStep(const CalibrationManifest& m, const ManifestImageReader& read);

struct RefineStepResult {
  RefineResult refine;                        ///< with the manifest's held parameters added, in RefineParam order
  std::size_t targets = 0, planes = 0;
  std::size_t distances_given = 0;            ///< images with a z_m
  std::size_t distances_used = 0;             ///< of those, the ones the range report accepted
  bool range_report = false;                  ///< the manifest named one
  std::string report_json;                    ///< refineReportJson
};

/// `calibrate refine` of manifest `m`.
RefineStepResult runRefineStep(const CalibrationManifest& m, const ManifestImageReader& read);

struct FovStepResult {
  FovResult fov;
  std::size_t targets = 0;                    ///< targets the fit used
};

/// `calibrate fov`: the targets CSV `targets_csv` (checked against the model's image), the FOV fit
/// (paper 2.3.2) started from `start`. DegenerateError prefixed "TARGETS: degenerate data: ".
FovStepResult runFovStep(const std::string& targets_csv, const ScannerParams& start, const FovOptions& options);

}  // namespace rangenav
