#pragma once
/// \file RangeCalibration.hpp
/// Standoff r0 and range unit delta from images of a plane at measured distances (paper §2.3.1,
/// docs/camera-model.md §4), in three layers:
///   (a) centreMedian: the median of the valid raw ranges of a window (7x7) around a pixel,
///       interpolated within the tied value when the ranges are integers (see centreMedian);
///   (b) mostConsistentMedian: one value per distance from that distance's image medians. Our
///       reading of the paper's "most consistent median over the four images" is the MEDIAN OF THE
///       MEDIANS (for an even count, the mean of the two middle ones): it is the value that agrees
///       with most of the others, and one wild image out of four cannot move it past the others;
///   (c) fitRange: Least-Median-of-Squares line fit (exhaustive over pairs of distances,
///       deterministic) to flag outliers with Rousseeuw's rule, then ordinary least squares
///       range = z / delta - r0 on the inliers, with standard errors from the OLS covariance.
/// calibrateRange runs (a)-(c) at the centre-FOV pixel (alpha = beta = 0 under the current H0,
/// V0), each window's median reduced to the centre ray with the current model (centreMedianOnAxis);
/// calibrateAlternating alternates it with the FOV step until r0, delta, H0, V0 settle.
#include <string>
#include <vector>

#include "calibration/FovCalibration.hpp"
#include "camera/ScannerModel.hpp"
#include "core/RangeImage.hpp"

namespace rangenav {

/// Median of the valid raw ranges in the window x window block centred on the nearest integer
/// pixel to (row, col) [range units]. Pixels of the block outside the image count as missing.
/// Integer ranges tied at the median value m give the grouped-data (interpolated) median
/// m - 1/2 + (n/2 - count below m) / (count at m), in [m - 1/2, m + 1/2]: the plain median of
/// integer data is an integer, and that rounding repeats across images and distances (with evenly
/// spaced distances it forms a ramp that tilts the line fit by more than its standard errors).
/// The scanner's noise dithers the rounding, so the interpolated median is nearly unbiased.
/// Without ties, or for non-integer ranges, it is the plain median.
/// min_valid = 0 means "more than half of the block". Throws InputError when the centre is outside
/// the image or window is not a positive odd number, DegenerateError when fewer than min_valid
/// pixels are valid; messages begin with `where` (name the file).
double centreMedian(const RangeImage& image, double row, double col, int window = 7, int min_valid = 0,
                    const std::string& where = "range image");

/// How much longer the raw range of pixel (row, col) reads than the centre ray's would to the
/// same depth: range - (z / delta - r0), with z the depth of the pixel's point under `model`
/// [range units]. Zero on the centre ray (alpha = beta = 0); about r (1 - cos theta) for a beam
/// theta off it, plus the difference of the internal paths.
double axisExcessUnits(const ScannerModel& model, int row, int col, double range_units);

/// centreMedian reduced to the centre ray.
struct AxisMedian {
  double raw_median_units = 0.0;  ///< centreMedian of the window [range units]
  double range_units = 0.0;       ///< the median reduced to the centre ray [range units]
  double excess_units = 0.0;      ///< raw_median_units - range_units [range units]
};

/// The window's median as the centre ray (alpha = beta = 0) would read it. The board of a range
/// calibration is perpendicular to that ray, so every pixel of the window sees the same depth z,
/// but the beams off the ray read longer by axisExcessUnits, about r (1/cos theta - 1) (theta up
/// to 3 pixels off the ray, plus half a pixel when the ray falls between pixels), and the plain
/// median of the window lies above the centre ray's range by a factor 1 + O(theta^2). That factor
/// does not vary with distance, so it passes into the slope and biases delta by about
/// -(mean theta^2 / 2) delta: -8e-5 relative on a 200 x 240 camera with 0.23 deg pixels, several
/// of its sigmas over many data sets. Here each pixel's range is reduced by its own excess (under
/// `model`, the current estimate: the excess hardly depends on r0 and delta) before the median;
/// whole raw ranges keep centreMedian's interpolation, each standing for its rounding interval
/// moved by its excess (with no excess this is centreMedian exactly). Same checks and errors as
/// centreMedian.
AxisMedian centreMedianOnAxis(const RangeImage& image, const ScannerModel& model, double row, double col,
                              int window = 7, int min_valid = 0, const std::string& where = "range image");

/// Median of the medians (mean of the two middle values for an even count) [range units].
/// Throws DegenerateError for an empty list.
double mostConsistentMedian(std::vector<double> medians);

/// One image's centre median at a measured plane distance.
struct RangeSample {
  double distance_m = 0.0;     ///< measured z distance of the plane [m]; equal values = one position
  double range_units = 0.0;    ///< centre median of the image [range units]
  double axis_correction_units = 0.0;  ///< what reduce_to_axis added to the raw median [range units]
};

struct RangeFitOptions {
  double lmeds_cutoff = 2.5;       ///< inlier if |r| <= cutoff * robust scale (Rousseeuw) [-]
  /// Floor on the robust scale [range units]: raw ranges are whole units, so residuals cannot be
  /// judged finer than the rounding error's standard deviation 1/sqrt(12) ~ 0.29 unit.
  double min_scale_units = 0.3;
  /// Standard deviation of a measured distance z_m [m] (0 = unknown). It raises the floor to
  /// hypot(min_scale_units, distance_sigma_m / delta): with a dozen distances the LMedS scale,
  /// taken from the best-fitting half, is often well below the noise every distance carries, and
  /// a band that tight rejects good distances.
  double distance_sigma_m = 0.0;
};

/// One row of the range-vs-distance table: one distance.
struct RangeTableRow {
  double distance_m = 0.0;     ///< [m]
  double range_units = 0.0;    ///< most consistent median [range units]
  int images = 0;              ///< images at this distance
  double spread_units = 0.0;   ///< max - min of that distance's image medians [range units]
  double residual_units = 0.0; ///< range - (z / delta - r0) of the final OLS line [range units]
  double lmeds_residual_units = 0.0;  ///< residual of the LMedS line [range units]
  bool inlier = true;          ///< kept by the LMedS rule
};

struct RangeFitResult {
  double standoff_units = 0.0;        ///< r0 [range units]
  double standoff_sigma_units = 0.0;  ///< standard error of r0 [range units]
  double range_unit_m = 0.0;          ///< delta [m per range unit]
  double range_unit_sigma_m = 0.0;    ///< standard error of delta [m]
  double slope_units_per_m = 0.0;     ///< 1 / delta [range units per m]
  double correlation = 0.0;           ///< correlation of the r0 and delta estimates [-]
  double lmeds_scale_units = 0.0;     ///< robust scale 1.4826 (1 + 5/(n-2)) sqrt(med r^2) [range units]
  double rms_units = 0.0;             ///< RMS of the inliers' OLS residuals [range units]
  int inliers = 0;
  std::vector<RangeTableRow> table;   ///< one row per distance, by increasing distance
};

/// LMedS + OLS fit of range = z / delta - r0 to per-image samples (grouped by equal distance_m,
/// reduced by mostConsistentMedian). Throws DegenerateError with fewer than 3 distinct distances
/// (saying when all samples are at one distance), fewer than 3 inliers, or a slope <= 0;
/// InputError for non-finite values or distances <= 0.
RangeFitResult fitRange(const std::vector<RangeSample>& samples, const RangeFitOptions& options = {});

/// The images taken at one measured plane distance.
struct RangeImageSet {
  double distance_m = 0.0;               ///< measured z distance of the plane [m]
  std::vector<RangeImage> images;        ///< usually 4
  std::vector<std::string> names;        ///< optional, one per image, for messages (file names)
};

struct RangeCalibrationOptions {
  int window = 7;       ///< median window [px], odd
  int min_valid = 0;    ///< minimum valid pixels in the window (0: more than half)
  /// Reduce each window's median to the centre ray (centreMedianOnAxis) with the current model;
  /// false gives the paper's plain centre median.
  bool reduce_to_axis = true;
  RangeFitOptions fit;
};

struct RangeCalibrationResult {
  ScannerParams params;      ///< `current` with r0 and delta replaced by the fit
  double centre_row = 0.0;   ///< centre-FOV pixel (beta = 0) used [px]
  double centre_col = 0.0;   ///< centre-FOV pixel (alpha = 0) used [px]
  std::vector<RangeSample> samples;  ///< one per image
  RangeFitResult fit;
};

/// (a)-(c) at the centre-FOV pixel of `current` (ScannerModel::rowFromBeta(0), colFromAlpha(0)).
RangeCalibrationResult calibrateRange(const std::vector<RangeImageSet>& sets, const ScannerParams& current,
                                      const RangeCalibrationOptions& options = {});

struct AlternatingOptions {
  RangeCalibrationOptions range;
  FovOptions fov;
  int max_rounds = 10;
  double standoff_tolerance_units = 1e-3;  ///< converged when r0 changes less [range units]
  double range_unit_tolerance = 1e-7;      ///< ... and delta changes less, relative [-]
  double offset_tolerance_rad = 1e-7;      ///< ... and H0 and V0 change less [rad]
};

/// Parameters after one range -> fov round.
struct AlternatingRound {
  int round = 0;                 ///< 1-based
  double centre_row = 0.0;       ///< centre-FOV pixel the range step used [px]
  double centre_col = 0.0;       ///< [px]
  double standoff_units = 0.0;   ///< r0 [range units]
  double range_unit_m = 0.0;     ///< delta [m]
  double h_fov_rad = 0.0, v_fov_rad = 0.0, h_offset_rad = 0.0, v_offset_rad = 0.0;  ///< [rad]
  double max_offset_change_rad = 0.0;    ///< max |change| of H0, V0 since the previous round [rad]
  double standoff_change_units = 0.0;    ///< |change| of r0 [range units]
  double range_unit_change = 0.0;        ///< |change| of delta, relative [-]
};

struct AlternatingResult {
  ScannerParams params;                 ///< final parameters
  RangeCalibrationResult range;         ///< last range step
  FovResult fov;                        ///< last FOV step
  std::vector<AlternatingRound> rounds;
  bool converged = false;
};

/// range -> fov -> range ... from `start` until r0, delta, H0, V0 change by less than the
/// tolerances between two rounds (or max_rounds).
AlternatingResult calibrateAlternating(const std::vector<RangeImageSet>& sets, const std::vector<FovTarget>& targets,
                                       const ScannerParams& start, const AlternatingOptions& options = {});

}  // namespace rangenav
