#pragma once
/// \file Manifest.hpp
/// The files a calibration run reads, parsed and checked line by line: the calibration manifest
/// (base model, plane images with their measured distances, a targets CSV), the targets CSV and
/// the validation manifest of the quality report. Parsing only: no image is read here (the CLI
/// reads them through io/), so errors can point at the exact line and column that named a file.
///
/// Calibration manifest (YAML; relative paths are relative to the manifest's folder):
///
///     model: perceptron5000-paper       # required: base model, a model YAML file or a profile
///     images:                           # plane images (calibrate range: required, >= 3 distances)
///       - {file: planes/plane_01_a.pcd, z_m: 1.60}   # z_m: measured plane distance [m]
///     targets: targets/targets.csv      # optional: targets CSV (calibrate range then alternates
///                                       # with the FOV step; calibrate refine uses them)
///     window_px: 7                      # optional: centre median window [px], odd
///     pixel_sigma_px: 0.1               # optional, refine: target pixel sigma [px]
///     survey_sigma_m: 0.001             # optional, refine: survey sigma per axis [m]
///     range_sigma_m: 0.002              # optional, refine: range noise sigma [m]
///     plane_distance_sigma_m: 0.001     # optional, range and refine: sigma of a measured z_m [m]
///     samples_per_plane: 300            # optional, refine: pixels used per plane image
///     hold: [h1, theta]                 # optional, refine: parameters held at the model's values
///     range_report: range.json          # optional, refine: the `calibrate range --report` of these
///                                       # images; z_m is used only for images it accepted
///
/// Targets CSV: a header naming the columns (any order) id, x_m, y_m, z_m, row, col and the
/// optional range_units; one target per line; empty lines and lines starting with '#' are skipped.
/// Positions are in the scanner frame [m]; row and col may be fractional [px]; range_units is
/// the raw range measured at the target [range units].
///
/// Validation manifest (quality report):
///
///     start_model: perceptron5000-paper   # optional: changes are reported from this model
///                                         # (default: the profile of the model under test)
///     reports: {range: range.json, fov: fov.json, refine: refine.json,   # optional, each optional
///               targets: targets/targets.json}  # `calibrate targets --report`: targets left out
///     thresholds: {plane_rms_m: 0.004, angle_error_deg: 0.5, target_rms_px: 0.5,
///                  range_rms_units: 1.0}  # optional, each optional (these are the defaults)
///     plane_extraction: {distance_threshold_m: 0.012, min_points: 400}   # optional
///     targets: targets/targets.csv        # optional: per-target residuals under the model
///     images:                             # required, non-empty
///       - file: validation/room.range
///         planes:                         # 'auto' (every plane found) or a list of seeds:
///           - {id: floor, pixel: [470, 256]}   # the plane found through that pixel [row, col]
///         angles:                         # optional: known angles between planes of this image
///           - {a: floor, b: back-wall, known_deg: 90}
///
/// Every error is a ConfigError (or InputError) whose message begins "file:line:column:".
#include <limits>
#include <string>
#include <vector>

#include "calibration/FovCalibration.hpp"
#include "calibration/Refinement.hpp"
#include "camera/ScannerModel.hpp"

namespace rangenav {

/// One plane image named by a calibration manifest.
struct ManifestImage {
  std::string file;     ///< path, resolved against the manifest's folder
  double z_m = std::numeric_limits<double>::quiet_NaN();  ///< measured plane distance [m]; NaN if not given
  std::string place;    ///< "manifest:line:column" of the entry, for messages
};

/// A parsed calibration manifest (calibrate range / calibrate refine).
struct CalibrationManifest {
  std::string path;                     ///< the manifest file
  std::string model;                    ///< base model: resolved file path or profile name
  std::string model_place;              ///< where `model` was given
  std::vector<ManifestImage> images;
  std::string targets;                  ///< targets CSV, resolved; "" when not given
  std::string targets_place;
  int window_px = 7;                    ///< centre median window [px]
  double pixel_sigma_px = 0.1;          ///< [px]
  double survey_sigma_m = 0.001;        ///< [m]
  double range_sigma_m = 0.002;         ///< [m]
  double plane_distance_sigma_m = 0.001;  ///< [m]
  int samples_per_plane = 300;          ///< [pixels]
  std::string range_report;             ///< resolved; "" when not given
  std::vector<RefineParam> hold;        ///< refine: parameters the user holds fixed
};

/// Parses manifest text; `path` names the file in messages and anchors relative paths.
CalibrationManifest parseCalibrationManifest(const std::string& text, const std::string& path);
CalibrationManifest loadCalibrationManifest(const std::string& path);

/// The manifest as YAML that parseCalibrationManifest(text, m.path) reads back as `m` (the
/// writer paired with the parser): paths inside m.path's folder written relative to it, numbers
/// in their shortest exact form, optional keys only when they differ from the defaults, and
/// `comment` (one or more lines) as a '#' header. `place` fields are not written.
std::string calibrationManifestYaml(const CalibrationManifest& m, const std::string& comment = "");

/// Targets read from a CSV, with the line each came from.
struct TargetsCsv {
  std::string path;
  std::vector<FovTarget> targets;
  std::vector<int> lines;     ///< 1-based line of each target
  bool has_ranges = false;    ///< the file had a range_units column
};

/// Parses targets CSV text (`where` names the file). Checks: header columns (required, unknown,
/// repeated), field count per line, numbers (finite), repeated ids, z_m > 0 (a target at or
/// behind the scanner plane cannot be imaged), row and col >= 0, range_units >= 0. Errors are
/// FormatErrors "file:line:column: column 'x_m': ...".
TargetsCsv parseTargetsCsv(const std::string& text, const std::string& where);
TargetsCsv loadTargetsCsv(const std::string& path);

/// Throws InputError naming file:line when a target lies outside the image of `params`
/// (row in [0, rows-1], col in [0, cols-1]).
void checkTargetsInImage(const TargetsCsv& csv, const ScannerParams& params);

/// CSV text with the header id,x_m,y_m,z_m,row,col[,range_units], numbers in their shortest
/// exact form (parseTargetsCsv reads back the same doubles). InputError for an id the parser
/// would read differently (empty, holding a comma or line break, blank at either end, or
/// starting with '#').
std::string targetsCsvText(const std::vector<FovTarget>& targets, bool with_ranges);

/// A plane of a validation image: found automatically or through a seed pixel.
struct ValidationPlane {
  std::string id;
  int row = -1, col = -1;   ///< seed pixel [px]
  std::string place;
};

/// A known angle between two planes of one validation image.
struct ValidationAngle {
  std::string a, b;         ///< plane ids
  double known_deg = 0.0;   ///< [deg], SegComp measure (folded into [0, 90])
  std::string place;
};

struct ValidationImage {
  std::string file;         ///< resolved path
  std::string place;
  bool auto_planes = false; ///< planes: auto
  std::vector<ValidationPlane> planes;
  std::vector<ValidationAngle> angles;
};

/// Pass/fail thresholds of the quality report.
struct ReportThresholds {
  double plane_rms_m = 0.004;       ///< worst plane RMS under the calibrated mirror model [m]
  double angle_error_deg = 0.5;     ///< worst |known - measured| angle under the mirror model [deg]
  double target_rms_px = 0.5;       ///< RMS target pixel residual [px]
  double range_rms_units = 1.0;     ///< RMS of the range-fit inliers [range units]
};

struct ValidationManifest {
  std::string path;
  std::string start_model;          ///< resolved file or profile; "" = the model's own profile
  std::string range_report, fov_report, refine_report;  ///< resolved paths, "" when not given
  std::string targets_report;       ///< `calibrate targets --report`, resolved; "" when not given
  std::string targets;              ///< targets CSV, resolved; "" when not given
  ReportThresholds thresholds;
  double distance_threshold_m = 0.012;  ///< plane extraction inlier band [m]
  int min_points = 400;                  ///< smallest plane extracted [points]
  std::vector<ValidationImage> images;
};

ValidationManifest parseValidationManifest(const std::string& text, const std::string& path);
ValidationManifest loadValidationManifest(const std::string& path);

/// The validation manifest as YAML that parseValidationManifest(text, v.path) reads back as `v`
/// (the same conventions as calibrationManifestYaml).
std::string validationManifestYaml(const ValidationManifest& v, const std::string& comment = "");

/// `file` relative to the folder of `manifest` (absolute paths unchanged).
std::string resolveRelativeTo(const std::string& manifest, const std::string& file);

}  // namespace rangenav
