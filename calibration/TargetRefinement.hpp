#pragma once
/// \file TargetRefinement.hpp
/// Sub-pixel centres of high-reflectance calibration targets in the intensity image (the paper's
/// §2.3.2 future work: "replaced by an image processing step yielding sub-pixel accuracy").
///
/// Starting from an approximate pixel position (within ~2 px), each target is refined in a square
/// window of `window_px` pixels centred on the nearest pixel to the current estimate:
///   - background = median of the window's border pixels, noise = 1.4826 * their MAD (at least
///     `noise_floor`, the quantization of integer intensities);
///   - checks: the window fits in the image, a peak at least `min_snr` noise (and `min_contrast`)
///     above the background, one bright blob only (4-connected pixels above half the peak; a second
///     blob of 2 or more pixels is "two peaks"), the blob does not touch the window border, at most
///     `max_saturated_fraction` of the blob at or above `saturation_level`;
///   - Centroid: intensity-weighted centroid of w = max(I - background - 3 noise, 0); the window is
///     moved to the new centre until its integer centre repeats;
///   - Gaussian: then a 2-D axis-aligned Gaussian (background, amplitude, row, col, sigma_row,
///     sigma_col) fitted to every window pixel by Levenberg-Marquardt (Eigen), started from the
///     centroid, re-windowed on the fitted centre; the centre's standard errors come from the
///     covariance s^2 (J^T J)^-1.
/// Row and column are pixel indices; a target exactly on pixel (r, c) has centre (r, c).
/// Failures throw DegenerateError (a target the image cannot locate) or InputError (bad
/// arguments, a position outside the image); messages start with `where`.
///
/// CSV files (header naming the columns in any order; '#' lines and blank lines skipped; errors
/// are FormatErrors "file:line:column: ..."):
///   approximate positions  id,row,col            [px]
///   survey                 id,x_m,y_m,z_m        scanner frame [m]
///   refined (no survey)    id,row,col,sigma_px,peak,background
#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "calibration/FovCalibration.hpp"

namespace rangenav {

enum class TargetMethod { Centroid, Gaussian };

/// "centroid" | "gaussian".
std::string toString(TargetMethod m);
/// Throws InputError naming `where` for anything but "centroid" or "gaussian".
TargetMethod targetMethodFromString(const std::string& s, const std::string& where);

/// A one-channel intensity image, row-major, row 0 at the top.
struct IntensityImage {
  int rows = 0;
  int cols = 0;
  std::vector<double> value;  ///< rows*cols [sensor intensity units]
  double at(int row, int col) const {
    return value[static_cast<std::size_t>(row) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(col)];
  }
};

struct TargetRefineOptions {
  TargetMethod method = TargetMethod::Centroid;  ///< the more accurate on area-sampled discs (docs/targets.md)
  int window_px = 21;                  ///< side of the square window [px], odd, >= 5
  int max_recentre = 10;               ///< window re-centrings before giving up
  double saturation_level = 255.0;     ///< [intensity units] values at or above it are saturated (inf: none)
  double max_saturated_fraction = 0.1; ///< largest fraction of the blob's pixels that may be saturated
  double min_snr = 5.0;                ///< smallest (peak - background) / noise
  double min_contrast = 2.0;           ///< [intensity units] smallest peak - background
  double noise_floor = 0.2886751345948129;  ///< [intensity units] lower bound of the noise estimate (1/sqrt(12))
  int max_function_evaluations = 400;  ///< Gaussian fit budget per window
};

/// Throws ConfigError naming the option when a value is out of range.
void validate(const TargetRefineOptions& o);

struct RefinedTarget {
  std::string id;
  double row = 0.0, col = 0.0;             ///< refined centre [px]
  double row_sigma_px = 0.0;               ///< predicted 1-sigma error of row [px]
  double col_sigma_px = 0.0;               ///< predicted 1-sigma error of col [px]
  double sigma_px = 0.0;                   ///< per-axis RMS of the two: sqrt((row^2 + col^2) / 2) [px]
  double peak = 0.0;                       ///< target intensity above the background [intensity units]
  double background = 0.0;                 ///< [intensity units]
  double noise = 0.0;                      ///< robust std of the window border [intensity units]
  double width_row_px = 0.0;               ///< blob std dev along rows (Gaussian sigma or second moment) [px]
  double width_col_px = 0.0;               ///< same along columns [px]
  double residual_rms = 0.0;               ///< Gaussian: RMS fit residual; centroid: border RMS about the background [intensity units]
  int blob_pixels = 0;                     ///< pixels above half the peak
  int iterations = 0;                      ///< window positions tried
  double shift_px = 0.0;                   ///< distance from the approximate position [px]
};

/// Refines one target near (row, col). `where` prefixes every error message (e.g. "a.csv:3: target 't1'").
RefinedTarget refineTarget(const IntensityImage& image, double row, double col, const TargetRefineOptions& options,
                           const std::string& where);

/// An approximate target position from an approximate-positions CSV.
struct ApproxTarget {
  std::string id;
  double row = 0.0, col = 0.0;  ///< [px]
  int line = 0;                 ///< 1-based line in the file
};

/// A surveyed target position.
struct SurveyPoint {
  std::string id;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  ///< scanner frame [m]
  int line = 0;
};

/// Parses `id,row,col` (row, col >= 0, finite; ids unique). `where` names the file.
std::vector<ApproxTarget> parseApproxCsv(const std::string& text, const std::string& where);
/// Parses `id,x_m,y_m,z_m` (finite; z_m > 0; ids unique).
std::vector<SurveyPoint> parseSurveyCsv(const std::string& text, const std::string& where);

/// A target the image could not locate (its window does not fit the image, or its centroid or
/// fit failed): left out of the refined list, with the reason.
struct SkippedTarget {
  std::string id;
  int line = 0;                  ///< 1-based line in the approximate-positions file
  double row = 0.0, col = 0.0;   ///< approximate position [px]
  std::string reason;            ///< the DegenerateError message, "file:line: target 'id': ..."
};

struct TargetRefinementResult {
  std::vector<RefinedTarget> refined;  ///< in the order of the approximate positions
  std::vector<SkippedTarget> skipped;  ///< left out, in the same order
};

/// Refines every target; a target the image cannot locate (DegenerateError of refineTarget) is
/// left out with its reason. Errors are prefixed "file:line: target 'id'". Throws InputError for
/// an empty list or a position outside the image, DegenerateError (listing the reasons) when
/// fewer than `min_targets` remain.
TargetRefinementResult refineTargets(const IntensityImage& image, const std::vector<ApproxTarget>& approx,
                                     const TargetRefineOptions& options, const std::string& approx_file,
                                     std::size_t min_targets = 3);

/// Whether the window of `options` around the nearest pixel to (row, col) fits in a
/// rows x cols image (refineTarget leaves out a target whose window does not fit).
bool targetWindowFits(double row, double col, int rows, int cols, const TargetRefineOptions& options);

/// Joins refined centres with the survey by id (in the order of `refined`). Throws InputError
/// naming file:line for a refined id missing from the survey, or a surveyed id without an
/// approximate position (a surveyed target that was left out is not an error).
std::vector<FovTarget> joinWithSurvey(const std::vector<RefinedTarget>& refined, const std::vector<ApproxTarget>& approx,
                                      const std::string& approx_file, const std::vector<SurveyPoint>& survey,
                                      const std::string& survey_file);

/// CSV text `id,row,col,sigma_px,peak,background` (full double precision).
std::string refinedTargetsCsvText(const std::vector<RefinedTarget>& refined);

/// '#' comment lines, one per left-out target ("# left out: t114 (row 56, col 4): reason"), to
/// append to either CSV (every reader skips them). "" when nothing was left out.
std::string skippedTargetsCsvComment(const std::vector<SkippedTarget>& skipped);

/// JSON of a `calibrate targets` run: {"refined": [...], "skipped": [{id, line, row, col,
/// reason}], "method", "window_px"}.
std::string targetRefinementJson(const TargetRefinementResult& r, const TargetRefineOptions& options);

}  // namespace rangenav
