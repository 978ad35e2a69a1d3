#pragma once
/// \file test_fit_synthetic.hpp
/// Seeded synthetic calibration data for the test_calibration_fit tests, generated with
/// ScannerModel's forward model (no simulator): plane images (raw range = round(rangeUnits(R))
/// with R from intersecting each pixel's ray with the plane plus Gaussian range noise) and
/// surveyed calibration targets.
#include <Eigen/Core>
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <random>
#include <utility>
#include <vector>

#include "calibration/FovCalibration.hpp"
#include "calibration/RangeCalibration.hpp"
#include "calibration/Refinement.hpp"
#include "camera/ModelConfig.hpp"
#include "camera/ScannerModel.hpp"
#include "core/Geometry.hpp"
#include "core/RangeImage.hpp"

namespace rangenav::testfit {

/// The camera the data come from.
inline ScannerParams truthParams() { return profile("perceptron5000-paper"); }

/// A deliberately wrong starting point (as before any calibration).
inline ScannerParams startParams() {
  ScannerParams p = truthParams();
  p.h_fov_rad = deg2rad(60.0);
  p.v_fov_rad = deg2rad(37.0);
  p.h_offset_rad = 0.0;
  p.v_offset_rad = 0.0;
  p.standoff_units = 600.0;
  p.range_unit_m = 0.0020;
  return p;
}

/// 14 plane distances from just beyond the standoff (1.354 m) to near the end of the ambiguity
/// interval ((r0 + 4095) delta = 9.81 m) [m].
inline std::vector<double> planeDistances() {
  std::vector<double> z;
  for (int i = 0; i < 14; ++i) z.push_back(1.6 + 0.6 * i);
  return z;
}

struct Noise {
  double range_m = 0.002;     ///< plane pixel and target range noise [m]
  double survey_m = 0.001;    ///< target survey noise per axis [m]
  double pixel_px = 0.1;      ///< target pixel noise [px]
  bool quantize = true;       ///< round raw ranges to whole units
};
inline Noise noNoise() { return Noise{0.0, 0.0, 0.0, false}; }

/// Raw range of pixel (row, col) looking at `plane`; false when there is no return: behind, or a
/// noise-free range within 10 units of either end of [0, 2^bits - 1] (nearer than the standoff,
/// or where the camera would wrap). Deciding on the noise-free range keeps the noise untruncated.
inline bool planeRaw(const ScannerModel& m, const Plane& plane, double row, double col, double noise_m, bool quantize,
                     std::mt19937& rng, double& raw) {
  const PixelRay ray = m.ray(row, col);
  const double nd = plane.normal.dot(ray.direction);
  if (!(std::fabs(nd) > 1e-9)) return false;
  const double t = (plane.d - plane.normal.dot(ray.origin)) / nd;
  if (!(t > 0)) return false;
  const double exact = m.rangeUnits(t + ray.internal_path_m);
  if (!(exact >= 10.0 && exact <= m.params().maxRangeUnits() - 10.0)) return false;
  std::normal_distribution<double> g(0.0, 1.0);
  raw = exact + (noise_m > 0 ? noise_m * g(rng) / m.params().range_unit_m : 0.0);
  if (quantize) raw = std::round(raw);
  return true;
}

/// Plane image with valid pixels only in (2 half + 1)^2 patches around `patch_centres` (row, col)
/// and, when grid_stride > 0, on a sparse grid; all other pixels have no return.
inline RangeImage planeImage(const ScannerModel& m, const Plane& plane, const Noise& noise, std::mt19937& rng,
                             const std::vector<std::pair<double, double>>& patch_centres, int half = 6,
                             int grid_stride = 0) {
  const ScannerParams& p = m.params();
  RangeImage img(p.rows, p.cols);
  std::vector<std::uint8_t> want(img.size(), 0);
  for (const auto& c : patch_centres) {
    const long r0 = std::lround(c.first), c0 = std::lround(c.second);
    for (long r = r0 - half; r <= r0 + half; ++r)
      for (long cc = c0 - half; cc <= c0 + half; ++cc)
        if (r >= 0 && r < p.rows && cc >= 0 && cc < p.cols) want[img.index(static_cast<int>(r), static_cast<int>(cc))] = 1;
  }
  if (grid_stride > 0)
    for (int r = grid_stride / 2; r < p.rows; r += grid_stride)
      for (int c = grid_stride / 2; c < p.cols; c += grid_stride) want[img.index(r, c)] = 1;
  for (int r = 0; r < p.rows; ++r)
    for (int c = 0; c < p.cols; ++c) {
      const std::size_t i = img.index(r, c);
      img.range[i] = 0.0;
      img.valid[i] = 0;
      double raw = 0;
      if (want[i] && planeRaw(m, plane, r, c, noise.range_m, noise.quantize, rng, raw)) {
        img.range[i] = raw;
        img.valid[i] = 1;
      }
    }
  return img;
}

/// Plane perpendicular to the centre ray (alpha = beta = 0, which leaves the origin along +z).
inline Plane perpendicularPlane(double z) {
  Plane pl;
  pl.normal = Eigen::Vector3d::UnitZ();
  pl.d = z;
  return pl;
}

/// The centre-FOV pixel (row, col) of a parameter set.
inline std::pair<double, double> centrePixel(const ScannerParams& p) {
  const ScannerModel m(p);
  return {m.rowFromBeta(0.0), m.colFromAlpha(0.0)};
}

/// Calibration targets: a side x side grid over the image (20 px margin, +-15 px jitter) at path
/// lengths 3-7 m, surveyed with survey_m noise, found at pixel_px noise, ranged with range_m noise.
inline std::vector<FovTarget> makeTargets(const ScannerModel& truth, const Noise& noise, std::mt19937& rng,
                                          int side = 6) {
  const ScannerParams& p = truth.params();
  std::uniform_real_distribution<double> jitter(-15.0, 15.0), path(3.0, 7.0);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<FovTarget> out;
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j) {
      FovTarget t;
      t.id = "t" + std::to_string(i) + "_" + std::to_string(j);
      const double row = 20.0 + (p.rows - 41.0) * i / (side - 1.0) + jitter(rng) * (i > 0 && i < side - 1);
      const double col = 20.0 + (p.cols - 41.0) * j / (side - 1.0) + jitter(rng) * (j > 0 && j < side - 1);
      const double R = path(rng);
      const Eigen::Vector3d x = truth.toPoint(row, col, truth.rangeUnits(R));
      t.position_m = x + noise.survey_m * Eigen::Vector3d(g(rng), g(rng), g(rng));
      t.row = row + noise.pixel_px * g(rng);
      t.col = col + noise.pixel_px * g(rng);
      t.range_units = truth.rangeUnits(R + noise.range_m * g(rng));
      out.push_back(t);
    }
  return out;
}

struct Dataset {
  std::vector<RangeImageSet> sets;  ///< range calibration images (patches around the centre pixel)
  std::vector<FovTarget> targets;
};

/// 14 distances (each moved by a uniform +-distance_jitter_m) x `images` plane images with
/// patches around the true and the start centre pixel, and 36 targets.
inline Dataset makeDataset(const ScannerParams& truth, const ScannerParams& start, const Noise& noise, unsigned seed,
                           int images = 4, double distance_jitter_m = 0.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-distance_jitter_m, distance_jitter_m);
  const ScannerModel m(truth);
  Dataset d;
  for (double z0 : planeDistances()) {
    const double z = z0 + (distance_jitter_m > 0 ? jitter(rng) : 0.0);
    RangeImageSet s;
    s.distance_m = z;
    for (int k = 0; k < images; ++k)
      s.images.push_back(planeImage(m, perpendicularPlane(z), noise, rng, {centrePixel(truth), centrePixel(start)}));
    d.sets.push_back(std::move(s));
  }
  d.targets = makeTargets(m, noise, rng);
  return d;
}

/// Plane images for the refinement: one perpendicular plane per calibration distance and four
/// planes tilted by 25 deg about the x and y axes, sampled on a 24 px grid; each measured
/// distance carries the survey noise.
inline std::vector<PlaneObservation> refinementPlanes(const ScannerParams& truth, const Noise& noise, std::mt19937& rng) {
  const ScannerModel m(truth);
  std::vector<Plane> planes;
  for (double z : planeDistances()) planes.push_back(perpendicularPlane(z));
  for (int k = 0; k < 4; ++k) {
    const double t = deg2rad(25.0) * (k % 2 ? 1 : -1);
    Plane p;
    p.normal = k < 2 ? Eigen::Vector3d(std::sin(t), 0, std::cos(t)) : Eigen::Vector3d(0, std::sin(t), std::cos(t));
    p.d = 3.0 + 0.5 * k;
    planes.push_back(p);
  }
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<PlaneObservation> out;
  for (std::size_t i = 0; i < planes.size(); ++i) {
    PlaneObservation o;
    o.name = "plane" + std::to_string(i);
    o.image = planeImage(m, planes[i], noise, rng, {}, 0, 24);
    o.distance_m = planes[i].d / planes[i].normal.z() + noise.survey_m * g(rng);
    out.push_back(std::move(o));
  }
  return out;
}

/// Expects `f` to throw E with a message containing `text`.
template <class E, class F>
void expectThrowWith(F f, const std::string& text) {
  try {
    f();
    ADD_FAILURE() << "no exception, expected one mentioning '" << text << "'";
  } catch (const E& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

}  // namespace rangenav::testfit
