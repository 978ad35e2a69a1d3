#pragma once
/// \file Report.hpp
/// The figures of a calibration run, as JSON a user (and the quality report) can read back:
///   - step reports of `calibrate range`, `calibrate fov` and `calibrate refine`
///     (rangeReportJson, fovReportJson, refineReportJson);
///   - the quality report: every parameter +- sigma and its change from the starting model, the
///     range fit, per-target residuals worst first, per validation plane the points, RMS and max
///     residual under the calibrated mirror model and under the orthogonal model (same pixels),
///     known against measured angles between plane pairs (SegComp measure), and a verdict per
///     check with its threshold (qualityReportJson), and the same as a self-contained HTML page
///     (qualityReportHtml).
/// Parameters are reported in display units: H, V, H0, V0, theta [deg], r0 [range units],
/// delta, h1, h2, l [m]. Plain computation: nothing is printed or written here.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "calibration/FovCalibration.hpp"
#include "calibration/Manifest.hpp"
#include "calibration/RangeCalibration.hpp"
#include "calibration/Refinement.hpp"
#include "camera/ScannerModel.hpp"
#include "core/Geometry.hpp"
#include "core/RangeImage.hpp"

namespace rangenav {

/// A parameter in display units.
struct ReportParameter {
  std::string name;   ///< "H", "V", "H0", "V0", "r0", "delta", "h1", "h2", "l", "theta"
  std::string unit;   ///< "deg", "range units" or "m"
  double value = 0.0; ///< [unit]
};

/// The ten model parameters of `p` in display units, in that order.
std::vector<ReportParameter> displayParameters(const ScannerParams& p);

/// JSON of the range step (with the alternation rounds and the last FOV step when `alternating`
/// is given). `image_names` names the samples (one per image, in order).
std::string rangeReportJson(const RangeCalibrationResult& range, const std::vector<std::string>& image_names,
                            const AlternatingResult* alternating);
std::string fovReportJson(const FovResult& fov);
std::string refineReportJson(const RefineResult& refine);

/// Residuals of one validation plane under the calibrated mirror model and the orthogonal model
/// with the same parameters (the same pixels, each fitted with its own least-squares plane).
struct PlaneCheck {
  std::string image;                     ///< validation image name
  std::string id;                        ///< plane id
  std::size_t points = 0;
  Plane mirror_plane, orthogonal_plane;
  double rms_mirror_m = 0.0, max_mirror_m = 0.0;          ///< [m]
  double rms_orthogonal_m = 0.0, max_orthogonal_m = 0.0;  ///< [m]
  std::vector<std::size_t> indices;          ///< row-major pixel indices
  std::vector<double> residuals_mirror_m;    ///< signed point-to-plane residual per index [m]
  std::vector<double> residuals_orthogonal_m;
  std::vector<double> range_m;           ///< per index: distance of the mirror-model point from the scanner [m]
  std::vector<double> incidence_deg;     ///< per index: angle between the line of sight and the plane normal [deg]
};

/// Converts the pixels `indices` of `image` with both models and fits their planes. Throws
/// InputError when an index is outside the image or invalid, DegenerateError with < 3 points.
PlaneCheck checkPlane(const RangeImage& image, const std::vector<std::size_t>& indices, const ScannerParams& calibrated,
                      const std::string& image_name, const std::string& id);

struct AngleCheck {
  std::string image, a, b;
  double known_deg = 0.0;         ///< [deg]
  double mirror_deg = 0.0;        ///< SegComp angle of the mirror-model planes [deg]
  double orthogonal_deg = 0.0;    ///< [deg]
};
AngleCheck checkAngle(const PlaneCheck& a, const PlaneCheck& b, double known_deg);

/// Residual of one target under the model being reported (predicted minus observed).
struct TargetCheck {
  std::string id;
  double row = 0.0, col = 0.0;        ///< observed [px]
  double row_residual_px = 0.0, col_residual_px = 0.0;
  double residual_px = 0.0;           ///< hypot [px]
  double residual_deg = 0.0;          ///< the same as a mirror angle [deg]
  double range_residual_m = 0.0;      ///< predicted minus measured range [m]; NaN without a range
};
/// Every target's residual, worst (largest residual_px) first.
std::vector<TargetCheck> checkTargets(const std::vector<FovTarget>& targets, const ScannerParams& model);

/// One input file of the report, with its checksum.
struct ReportInputFile {
  std::string role;            ///< "model", "validation manifest", "range report", ...
  std::string file;
  std::string sha256;          ///< hex digest of the file's bytes
  std::uintmax_t bytes = 0;
};

/// Where a report came from.
struct ReportProvenance {
  std::string version;         ///< rangenav version
  std::string date_utc;        ///< ISO 8601, e.g. "2026-12-17T05:04:00Z"
  std::string command_line;
  std::vector<ReportInputFile> inputs;
};

/// SHA-256 of `bytes` as 64 lower-case hex digits (OpenSSL).
std::string sha256Hex(const std::string& bytes);
/// `bytes` in base64 (RFC 4648, with padding): for data: URIs.
std::string base64Encode(const std::string& bytes);
/// A ReportInputFile for `file`: reads it and records its size and SHA-256. Throws IoError.
ReportInputFile describeInputFile(const std::string& role, const std::string& file);

/// Covariance of model parameters (SI units: rad, range units, m) from the step reports.
struct ParameterCovariance {
  std::vector<RefineParam> params;
  Eigen::MatrixXd covariance;  ///< [SI units^2]
  std::string source;          ///< "refine" (full matrix) or "range + fov" (their 2 x 2 blocks); "" if none
};

/// The covariance of the latest step report that has one: `calibrate refine` (its full matrix),
/// else the range step's (r0, delta) block and the FOV step's (H, H0) and (V, V0) blocks. Reports
/// whose values differ from `model` are not used. Empty (source "") when no report gives one.
ParameterCovariance covarianceFromReports(const std::string& range_json, const std::string& fov_json,
                                          const std::string& refine_json, const ScannerParams& model);

/// 1-sigma position error of the point the model makes of a fixed raw range reading, propagated
/// from the parameter covariance: sigma = sqrt(trace(J C J^T)), J = d toPoint(row, col, r) /
/// d params (central differences). The reading r is the one of beam length `range_m` under the
/// model (r = range_m / delta - r0).
struct UncertaintyMap {
  double range_m = 0.0;               ///< [m]
  int rows = 0, cols = 0;
  std::vector<double> sigma_m;        ///< rows * cols, row-major [m]
  std::string source;                 ///< ParameterCovariance::source
  std::vector<std::string> parameters;
  double min_m = 0.0, median_m = 0.0, max_m = 0.0;  ///< over the image [m]
};
/// The position error at one pixel [m].
double pointSigma(const ScannerParams& model, const ParameterCovariance& c, double row, double col, double range_units);
/// The map over the whole image. Throws InputError when c has no parameters or range_m is not
/// inside the model's standoff .. ambiguity interval.
UncertaintyMap uncertaintyMap(const ScannerParams& model, const ParameterCovariance& c, double range_m);

/// A PNG of the report, inlined into report.html.
struct ReportPlot {
  std::string name;     ///< file name beside the report (also written there)
  std::string caption;
  std::string png;      ///< the file's bytes
};

struct ReportInputs {
  std::string model_name;                 ///< the model file under test
  ScannerParams model;
  std::string start_name;                 ///< the starting model (profile or file)
  ScannerParams start;
  std::string range_json, fov_json, refine_json;  ///< step reports (text), "" when not given
  std::vector<PlaneCheck> planes;
  std::vector<std::string> missing_planes;        ///< "image: id" of seeded planes not found
  std::vector<AngleCheck> angles;
  std::vector<TargetCheck> targets;
  ReportThresholds thresholds;
  std::vector<std::string> plots;         ///< PNG files beside the report (names relative to it)
  std::string targets_json;               ///< `calibrate targets --report` (text), "" when not given
  std::optional<ScannerParams> truth;     ///< the true camera (simulated data), for errors in sigma
  std::string truth_name;
  ReportProvenance provenance;
  std::optional<UncertaintyMap> uncertainty;
  std::vector<std::string> notes;         ///< added to report.json's notes
};

/// One verdict line.
struct Verdict {
  std::string check;       ///< what is checked
  double value = 0.0;      ///< measured figure
  double threshold = 0.0;  ///< limit
  std::string unit;
  std::string rule;        ///< e.g. "<=" (pass when value <= threshold)
  bool pass = false;
  bool count = false;      ///< value and threshold are counts (printed as integers)
  bool informative = false;  ///< shown for comparison; not part of the overall verdict
};
std::vector<Verdict> verdicts(const ReportInputs& in);

/// report.json: keys provenance, parameters, truth, changes, range_fit, refinement (with the
/// observation groups), targets, targets_left_out, planes (with their coefficients), angles,
/// uncertainty, verdicts, plots, notes (see docs/calibration.md).
std::string qualityReportJson(const ReportInputs& in);
/// report.html from the text of report.json: one self-contained page, `plots` inlined as
/// base64 PNG data URIs.
std::string qualityReportHtml(const std::string& report_json, const std::vector<ReportPlot>& plots = {});

}  // namespace rangenav
