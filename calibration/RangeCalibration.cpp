#include "calibration/RangeCalibration.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/Error.hpp"
#include "calibration/Median.hpp"
#include "core/Geometry.hpp"
#include "camera/Equations.hpp"

namespace rangenav {

namespace {

using calibration_detail::medianOf;

/// The median of raw ranges, resolved below one range unit when they are integers: a plain median
/// of integer data is an integer, and its rounding error (up to half a unit) repeats from image
/// to image and distance to distance, so it biases the line fit and escapes its standard errors.
/// With ties at the median value m, the grouped-data median m - 1/2 + (n/2 - below) / at_m puts
/// the median inside m's unit interval by how the samples fall around it; the sensor's own noise
/// dithers the rounding, so this is close to unbiased. Without ties, or for non-integer data, it
/// is the plain median (the formula then gives m itself).
double windowMedian(std::vector<double> v) {
  const double m = medianOf(v);
  if (m != std::floor(m)) return m;  // between two different middle values: nothing tied at m
  std::size_t below = 0, at = 0;
  for (const double x : v) {
    if (x != std::floor(x)) return m;  // not integer data
    below += x < m;
    at += x == m;
  }
  if (at < 2) return m;
  return m - 0.5 + (0.5 * static_cast<double>(v.size()) - static_cast<double>(below)) / static_cast<double>(at);
}

std::string num(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

}  // namespace

namespace {

/// One valid pixel of a centre window.
struct WindowPixel {
  int row, col;
  double range_units;
};

/// The valid pixels of the window x window block centred on the nearest integer pixel to
/// (row, col), with centreMedian's checks and messages.
std::vector<WindowPixel> windowPixels(const RangeImage& image, double row, double col, int window, int min_valid,
                                      const std::string& where) {
  image.checkConsistent(where);
  if (window < 1 || window % 2 == 0)
    throw InputError(where + ": median window must be a positive odd number of pixels, got " + std::to_string(window));
  if (!std::isfinite(row) || !std::isfinite(col))
    throw InputError(where + ": median centre pixel is not finite");
  const long r0 = std::lround(row), c0 = std::lround(col);
  if (r0 < 0 || r0 >= image.rows || c0 < 0 || c0 >= image.cols)
    throw InputError(where + ": median centre (row " + num(row) + ", col " + num(col) + ") is outside the " +
                     std::to_string(image.rows) + " x " + std::to_string(image.cols) + " image");
  const int half = window / 2;
  const int need = min_valid > 0 ? min_valid : window * window / 2 + 1;
  std::vector<WindowPixel> pixels;
  pixels.reserve(static_cast<std::size_t>(window) * static_cast<std::size_t>(window));
  for (long r = r0 - half; r <= r0 + half; ++r) {
    if (r < 0 || r >= image.rows) continue;
    for (long c = c0 - half; c <= c0 + half; ++c) {
      if (c < 0 || c >= image.cols) continue;
      const std::size_t i = image.index(static_cast<int>(r), static_cast<int>(c));
      if (image.valid[i] && std::isfinite(image.range[i]))
        pixels.push_back({static_cast<int>(r), static_cast<int>(c), image.range[i]});
    }
  }
  if (static_cast<int>(pixels.size()) < need || pixels.empty())
    throw DegenerateError(where + ": only " + std::to_string(pixels.size()) + " valid pixels in the " +
                          std::to_string(window) + "x" + std::to_string(window) + " window at (row " +
                          std::to_string(r0) + ", col " + std::to_string(c0) + "), expected at least " +
                          std::to_string(need));
  return pixels;
}

double medianOfPixels(const std::vector<WindowPixel>& pixels) {
  std::vector<double> values;
  values.reserve(pixels.size());
  for (const WindowPixel& p : pixels) values.push_back(p.range_units);
  return windowMedian(std::move(values));
}

}  // namespace

double centreMedian(const RangeImage& image, double row, double col, int window, int min_valid,
                    const std::string& where) {
  return medianOfPixels(windowPixels(image, row, col, window, min_valid, where));
}

double axisExcessUnits(const ScannerModel& model, int row, int col, double range_units) {
  const ScannerParams& p = model.params();
  const double z = model.toPoint(row, col, range_units).z();
  return range_units - eq::rangeUnits(z, p.standoff_units, p.range_unit_m);
}

namespace {

/// The median of values[i] - shift[i]. For integer values (whole raw ranges) each stands for its
/// rounding interval [v - 1/2, v + 1/2], moved by its shift, and the median is the x where those
/// unit intervals put half their mass below: sum_i clamp(x - (v_i - shift_i - 1/2), 0, 1) = n/2.
/// With every shift 0 that is windowMedian's interpolated median, exactly.
double shiftedMedian(const std::vector<double>& values, const std::vector<double>& shift) {
  bool integers = true;
  for (const double v : values) integers = integers && v == std::floor(v);
  std::vector<double> lo(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) lo[i] = values[i] - shift[i];
  if (!integers) return medianOf(std::move(lo));
  for (double& x : lo) x -= 0.5;
  const double half = 0.5 * static_cast<double>(values.size());
  auto mass = [&](double x) {
    double m = 0.0;
    for (const double l : lo) m += std::clamp(x - l, 0.0, 1.0);
    return m;
  };
  // mass() is continuous and non-decreasing, 0 at min(lo) and n at max(lo) + 1: bisect for n/2,
  // then solve the linear piece that holds it.
  double a = *std::min_element(lo.begin(), lo.end()), b = *std::max_element(lo.begin(), lo.end()) + 1.0;
  for (int it = 0; it < 200 && b - a > 1e-13 * std::max(1.0, std::fabs(b)); ++it) {
    const double mid = 0.5 * (a + b);
    (mass(mid) < half ? a : b) = mid;
  }
  double slope = 0.0;
  for (const double l : lo) slope += (a >= l && a < l + 1.0) ? 1.0 : 0.0;
  return slope > 0 ? a + (half - mass(a)) / slope : 0.5 * (a + b);
}

}  // namespace

AxisMedian centreMedianOnAxis(const RangeImage& image, const ScannerModel& model, double row, double col, int window,
                              int min_valid, const std::string& where) {
  const std::vector<WindowPixel> pixels = windowPixels(image, row, col, window, min_valid, where);
  std::vector<double> values, excess;
  values.reserve(pixels.size());
  excess.reserve(pixels.size());
  for (const WindowPixel& p : pixels) {
    values.push_back(p.range_units);
    excess.push_back(axisExcessUnits(model, p.row, p.col, p.range_units));
  }
  AxisMedian m;
  m.raw_median_units = windowMedian(values);
  m.range_units = shiftedMedian(values, excess);
  m.excess_units = m.raw_median_units - m.range_units;
  return m;
}

double mostConsistentMedian(std::vector<double> medians) {
  if (medians.empty()) throw DegenerateError("range calibration: no image medians to choose from");
  return medianOf(std::move(medians));
}

RangeFitResult fitRange(const std::vector<RangeSample>& samples, const RangeFitOptions& options) {
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (!std::isfinite(samples[i].distance_m) || !std::isfinite(samples[i].range_units))
      throw InputError("range calibration: sample #" + std::to_string(i) + " is not finite (expected numbers)");
    if (!(samples[i].distance_m > 0))
      throw InputError("range calibration: sample #" + std::to_string(i) + " has distance " + num(samples[i].distance_m) +
                       " m (expected > 0)");
  }
  // Group the images by distance; one most consistent median per distance.
  std::vector<RangeSample> sorted = samples;
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const RangeSample& a, const RangeSample& b) { return a.distance_m < b.distance_m; });
  RangeFitResult res;
  for (std::size_t i = 0; i < sorted.size();) {
    std::size_t j = i;
    std::vector<double> meds;
    while (j < sorted.size() && sorted[j].distance_m == sorted[i].distance_m) meds.push_back(sorted[j++].range_units);
    RangeTableRow row;
    row.distance_m = sorted[i].distance_m;
    row.images = static_cast<int>(meds.size());
    const auto [lo, hi] = std::minmax_element(meds.begin(), meds.end());
    row.spread_units = *hi - *lo;
    row.range_units = mostConsistentMedian(meds);
    res.table.push_back(row);
    i = j;
  }
  const std::size_t n = res.table.size();
  if (n == 1)
    throw DegenerateError("range calibration: all " + std::to_string(samples.size()) + " images are at one distance (" +
                          num(res.table[0].distance_m) + " m); need at least 3 distinct distances");
  if (n < 3)
    throw DegenerateError("range calibration: need at least 3 distinct distances, got " + std::to_string(n));

  // Least Median of Squares: every line through two distances; minimise the h-th smallest squared
  // residual, h = floor(n/2) + 1 (Rousseeuw & Leroy, p = 2). First minimum wins (deterministic).
  const std::size_t h = n / 2 + 1;
  double best = std::numeric_limits<double>::infinity(), best_a = 0, best_b = 0;
  std::vector<double> r2(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const RangeTableRow &p = res.table[i], &q = res.table[j];
      const double b = (q.range_units - p.range_units) / (q.distance_m - p.distance_m);
      const double a = p.range_units - b * p.distance_m;
      for (std::size_t k = 0; k < n; ++k) {
        const double r = res.table[k].range_units - (a + b * res.table[k].distance_m);
        r2[k] = r * r;
      }
      std::nth_element(r2.begin(), r2.begin() + static_cast<std::ptrdiff_t>(h - 1), r2.end());
      if (r2[h - 1] < best) {
        best = r2[h - 1];
        best_a = a;
        best_b = b;
      }
    }
  }
  // Rousseeuw's rule: robust scale with the small-sample correction, inliers within cutoff * scale.
  res.lmeds_scale_units = 1.4826 * (1.0 + 5.0 / static_cast<double>(n - 2)) * std::sqrt(best);
  // best_b is range units per metre, so distance_sigma_m * best_b is that noise in range units.
  const double floor_units = std::hypot(options.min_scale_units, options.distance_sigma_m * best_b);
  const double band = options.lmeds_cutoff * std::max(res.lmeds_scale_units, floor_units);
  std::vector<std::size_t> in;
  for (std::size_t k = 0; k < n; ++k) {
    RangeTableRow& row = res.table[k];
    row.lmeds_residual_units = row.range_units - (best_a + best_b * row.distance_m);
    row.inlier = std::fabs(row.lmeds_residual_units) <= band;
    if (row.inlier) in.push_back(k);
  }
  res.inliers = static_cast<int>(in.size());
  if (in.size() < 3)
    throw DegenerateError("range calibration: only " + std::to_string(in.size()) + " of " + std::to_string(n) +
                          " distances are LMedS inliers; need at least 3");

  // Ordinary least squares range = a + b z on the inliers; a = -r0, b = 1/delta.
  const Eigen::Index m = static_cast<Eigen::Index>(in.size());
  Eigen::MatrixXd A(m, 2);
  Eigen::VectorXd y(m);
  for (Eigen::Index k = 0; k < m; ++k) {
    A(k, 0) = 1.0;
    A(k, 1) = res.table[in[static_cast<std::size_t>(k)]].distance_m;
    y(k) = res.table[in[static_cast<std::size_t>(k)]].range_units;
  }
  const Eigen::Vector2d c = A.colPivHouseholderQr().solve(y);
  const double a = c(0), b = c(1);
  if (!(b > 0))
    throw DegenerateError("range calibration: fitted slope " + num(b) +
                          " range units per m (expected > 0: range must grow with distance)");
  const Eigen::VectorXd r = y - A * c;
  const double s2 = r.squaredNorm() / static_cast<double>(m - 2);
  const Eigen::Matrix2d cov = s2 * (A.transpose() * A).inverse();
  res.standoff_units = -a;
  res.standoff_sigma_units = std::sqrt(cov(0, 0));
  res.slope_units_per_m = b;
  res.range_unit_m = 1.0 / b;
  res.range_unit_sigma_m = std::sqrt(cov(1, 1)) / (b * b);  // d(1/b)/db = -1/b^2
  const double sa = std::sqrt(cov(0, 0)), sb = std::sqrt(cov(1, 1));
  // r0 = -a and delta = 1/b: both derivatives negative, so the correlation keeps cov(a, b)'s sign.
  res.correlation = (sa > 0 && sb > 0) ? cov(0, 1) / (sa * sb) : 0.0;
  res.rms_units = std::sqrt(r.squaredNorm() / static_cast<double>(m));
  for (auto& row : res.table) row.residual_units = row.range_units - (a + b * row.distance_m);
  return res;
}

RangeCalibrationResult calibrateRange(const std::vector<RangeImageSet>& sets, const ScannerParams& current,
                                      const RangeCalibrationOptions& options) {
  const ScannerModel model(current);
  RangeCalibrationResult res;
  res.centre_row = model.rowFromBeta(0.0);
  res.centre_col = model.colFromAlpha(0.0);
  for (std::size_t s = 0; s < sets.size(); ++s) {
    const RangeImageSet& set = sets[s];
    for (std::size_t i = 0; i < set.images.size(); ++i) {
      const std::string where = i < set.names.size() && !set.names[i].empty()
                                    ? set.names[i]
                                    : "range image " + std::to_string(i) + " at " + num(set.distance_m) + " m";
      checkImageSize(set.images[i].rows, set.images[i].cols, current, where + ": image");
      RangeSample sample;
      sample.distance_m = set.distance_m;
      if (options.reduce_to_axis) {
        const AxisMedian m = centreMedianOnAxis(set.images[i], model, res.centre_row, res.centre_col, options.window,
                                                options.min_valid, where);
        sample.range_units = m.range_units;
        sample.axis_correction_units = -m.excess_units;
      } else {
        sample.range_units = centreMedian(set.images[i], res.centre_row, res.centre_col, options.window,
                                          options.min_valid, where);
      }
      res.samples.push_back(sample);
    }
  }
  res.fit = fitRange(res.samples, options.fit);
  res.params = current;
  res.params.standoff_units = res.fit.standoff_units;
  res.params.range_unit_m = res.fit.range_unit_m;
  return res;
}

AlternatingResult calibrateAlternating(const std::vector<RangeImageSet>& sets, const std::vector<FovTarget>& targets,
                                       const ScannerParams& start, const AlternatingOptions& options) {
  AlternatingResult res;
  ScannerParams p = start;
  for (int round = 1; round <= std::max(1, options.max_rounds); ++round) {
    const ScannerParams before = p;
    res.range = calibrateRange(sets, p, options.range);
    p = res.range.params;
    res.fov = calibrateFov(targets, p, options.fov);
    p = res.fov.params;
    AlternatingRound r;
    r.round = round;
    r.centre_row = res.range.centre_row;
    r.centre_col = res.range.centre_col;
    r.standoff_units = p.standoff_units;
    r.range_unit_m = p.range_unit_m;
    r.h_fov_rad = p.h_fov_rad;
    r.v_fov_rad = p.v_fov_rad;
    r.h_offset_rad = p.h_offset_rad;
    r.v_offset_rad = p.v_offset_rad;
    r.max_offset_change_rad = std::max(std::fabs(p.h_offset_rad - before.h_offset_rad), std::fabs(p.v_offset_rad - before.v_offset_rad));
    r.standoff_change_units = std::fabs(p.standoff_units - before.standoff_units);
    r.range_unit_change = std::fabs(p.range_unit_m - before.range_unit_m) / p.range_unit_m;
    res.rounds.push_back(r);
    if (r.max_offset_change_rad < options.offset_tolerance_rad &&
        r.standoff_change_units < options.standoff_tolerance_units && r.range_unit_change < options.range_unit_tolerance) {
      res.converged = true;
      break;
    }
  }
  res.params = p;
  return res;
}

}  // namespace rangenav
