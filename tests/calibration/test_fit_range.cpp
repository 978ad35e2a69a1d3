// Range calibration (paper §2.3.1): centre medians, most consistent median, LMedS + OLS line,
// and the range <-> FOV alternation, on seeded synthetic plane images.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "calibration/RangeCalibration.hpp"
#include "core/Error.hpp"
#include "test_fit_synthetic.hpp"

using namespace rangenav;
using namespace rangenav::testfit;

namespace {

/// Independent ordinary least squares y = a + b x from the textbook sums.
struct Ols {
  double a, b, sa, sb;
};
Ols olsBySums(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) mx += x[i] / n, my += y[i] / n;
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) sxx += (x[i] - mx) * (x[i] - mx), sxy += (x[i] - mx) * (y[i] - my);
  Ols o;
  o.b = sxy / sxx;
  o.a = my - o.b * mx;
  double rss = 0;
  for (std::size_t i = 0; i < x.size(); ++i) rss += std::pow(y[i] - o.a - o.b * x[i], 2);
  const double s = std::sqrt(rss / (n - 2));
  o.sb = s / std::sqrt(sxx);
  o.sa = s * std::sqrt(1.0 / n + mx * mx / sxx);
  return o;
}

}  // namespace

TEST(CentreMedian, MedianOfValidWindowPixelsAroundNearestPixel) {
  RangeImage img(20, 30);
  for (int r = 0; r < img.rows; ++r)
    for (int c = 0; c < img.cols; ++c) {
      img.range[img.index(r, c)] = 100.0 * r + c;
      img.valid[img.index(r, c)] = 1;
    }
  // 7x7 window at (10, 12): values 100 r + c, r in 7..13, c in 9..15; the median is the centre value.
  EXPECT_DOUBLE_EQ(centreMedian(img, 10.0, 12.0), 1012.0);
  // Fractional centre: nearest integer pixel (10.4 -> 10, 11.6 -> 12).
  EXPECT_DOUBLE_EQ(centreMedian(img, 10.4, 11.6), 1012.0);
  // 3x3 with a wild centre: sorted 911 912 913 1011 1013 1111 1112 1113 1e6 -> 1013.
  img.range[img.index(10, 12)] = 1e6;
  EXPECT_DOUBLE_EQ(centreMedian(img, 10, 12, 3), 1013.0);
  // Invalid pixels do not count: drop the wild one -> 8 values, mean of the middle two (1011, 1013).
  img.valid[img.index(10, 12)] = 0;
  EXPECT_DOUBLE_EQ(centreMedian(img, 10, 12, 3), 1012.0);
  // At the corner only the 4x4 inside part of the 7x7 window exists: 16 < 25 valid -> degenerate.
  expectThrowWith<DegenerateError>([&] { centreMedian(img, 0, 0, 7, 0, "scan7.rimg"); }, "scan7.rimg");
  // ... unless the caller accepts fewer: 0..3, 100..103, 200..203, 300..303 -> (103 + 200) / 2.
  EXPECT_DOUBLE_EQ(centreMedian(img, 0, 0, 7, 16), 151.5);
  expectThrowWith<InputError>([&] { centreMedian(img, 25, 3); }, "outside");
  expectThrowWith<InputError>([&] { centreMedian(img, 5, 5, 4); }, "odd");
}

// Integer ranges: the interpolated median inside the tied value, and what it buys: with the
// sensor noise as dither it is nearly unbiased where the plain median keeps the rounding error.
TEST(CentreMedian, IntegerRangesGiveTheInterpolatedMedianAndDitherRemovesTheRoundingBias) {
  RangeImage img(7, 7);
  std::fill(img.valid.begin(), img.valid.end(), 1);
  // 20 pixels at 5, 29 at 6: plain median 6, interpolated 6 - 1/2 + (24.5 - 20) / 29.
  for (std::size_t i = 0; i < img.size(); ++i) img.range[i] = i < 20 ? 5.0 : 6.0;
  EXPECT_NEAR(centreMedian(img, 3, 3), 5.5 + 4.5 / 29.0, 1e-12);
  // All equal: the value itself (the interpolation stays inside [m - 1/2, m + 1/2] and is m here).
  std::fill(img.range.begin(), img.range.end(), 9.0);
  EXPECT_DOUBLE_EQ(centreMedian(img, 3, 3), 9.0);
  // Non-integer ranges are never interpolated.
  for (std::size_t i = 0; i < img.size(); ++i) img.range[i] = i < 20 ? 5.25 : 6.25;
  EXPECT_DOUBLE_EQ(centreMedian(img, 3, 3), 6.25);
  // Dithered rounding: true range x + k/10, Gaussian noise of 0.8 units, rounded to integers.
  std::mt19937 rng(17);
  std::normal_distribution<double> noise(0.0, 0.8);
  for (int k = 0; k < 10; ++k) {
    const double x = 1000.0 + 0.1 * k;
    double sum_interp = 0.0, sum_plain = 0.0;
    const int trials = 400;
    for (int t = 0; t < trials; ++t) {
      std::vector<double> v(49);
      for (std::size_t i = 0; i < img.size(); ++i) v[i] = img.range[i] = std::round(x + noise(rng));
      sum_interp += centreMedian(img, 3, 3) - x;
      std::nth_element(v.begin(), v.begin() + 24, v.end());
      sum_plain += v[24] - x;
    }
    // Standard error of the mean of 400 medians of 49 samples: about 1.25 * 0.8 / 7 / 20 = 0.007.
    EXPECT_LT(std::fabs(sum_interp / trials), 0.04) << "x = " << x;
    if (k == 3) {
      EXPECT_LT(sum_plain / trials, -0.2) << "the plain median keeps round(x) - x = -0.3";
    }
  }
}

TEST(MostConsistentMedian, IsTheMedianOfTheMedians) {
  EXPECT_DOUBLE_EQ(mostConsistentMedian({1500.0, 1501.0, 1502.0, 2400.0}), 1501.5);  // one wild image
  EXPECT_DOUBLE_EQ(mostConsistentMedian({7.0, 3.0, 5.0}), 5.0);
  EXPECT_DOUBLE_EQ(mostConsistentMedian({4.0}), 4.0);
  EXPECT_THROW(mostConsistentMedian({}), DegenerateError);
}

TEST(FitRange, ExactLineIsRecoveredExactly) {
  const double r0 = 656.0, delta = 0.0020644;
  std::vector<RangeSample> s;
  for (double z : planeDistances())
    for (int k = 0; k < 4; ++k) s.push_back({z, z / delta - r0});
  const RangeFitResult f = fitRange(s);
  EXPECT_NEAR(f.standoff_units, r0, 1e-8);
  EXPECT_NEAR(f.range_unit_m / delta - 1.0, 0.0, 1e-12);
  EXPECT_EQ(f.inliers, 14);
  ASSERT_EQ(f.table.size(), 14u);
  for (const auto& row : f.table) {
    EXPECT_TRUE(row.inlier);
    EXPECT_EQ(row.images, 4);
    EXPECT_NEAR(row.residual_units, 0.0, 1e-8);
  }
  EXPECT_LT(f.standoff_sigma_units, 1e-8);
}

TEST(FitRange, OlsAndStandardErrorsMatchTextbookSums) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 0.3);
  const double r0 = 656.0, delta = 0.0020644;
  std::vector<RangeSample> s;
  std::vector<double> x, y;
  for (double z : planeDistances()) {
    const double v = z / delta - r0 + g(rng);
    s.push_back({z, v});
    x.push_back(z);
    y.push_back(v);
  }
  RangeFitOptions opt;
  opt.lmeds_cutoff = 1e9;  // keep every point, so that OLS sees the same data as the sums
  const RangeFitResult f = fitRange(s, opt);
  const Ols o = olsBySums(x, y);
  EXPECT_NEAR(f.standoff_units, -o.a, 1e-8);
  EXPECT_NEAR(f.slope_units_per_m, o.b, 1e-9);
  EXPECT_NEAR(f.range_unit_m, 1.0 / o.b, 1e-15);
  EXPECT_NEAR(f.standoff_sigma_units, o.sa, 1e-9);
  EXPECT_NEAR(f.range_unit_sigma_m, o.sb / (o.b * o.b), 1e-15);  // delta = 1/b: sigma_b / b^2
  EXPECT_GT(f.standoff_sigma_units, 0.0);
}

TEST(FitRange, LmedsRejectsOutlierDistancesAndMedianRejectsOutlierImages) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 0.3);
  const double r0 = 656.0, delta = 0.0020644;
  std::vector<RangeSample> s;
  const std::vector<double> zs = planeDistances();
  for (std::size_t i = 0; i < zs.size(); ++i) {
    for (int k = 0; k < 4; ++k) {
      double v = zs[i] / delta - r0 + g(rng);
      if (k == 2) v += 900.0;                  // one wild image at every distance
      if (i == 3 || i == 9) v += 25.0;         // two distances mis-measured by ~5 cm
      s.push_back({zs[i], v});
    }
  }
  const RangeFitResult f = fitRange(s);
  ASSERT_EQ(f.table.size(), zs.size());
  for (std::size_t i = 0; i < zs.size(); ++i) {
    EXPECT_EQ(f.table[i].inlier, !(i == 3 || i == 9)) << "distance " << zs[i];
    EXPECT_GT(f.table[i].spread_units, 800.0);
  }
  EXPECT_EQ(f.inliers, 12);
  EXPECT_NEAR(f.standoff_units, r0, 1.0);
  EXPECT_NEAR(f.range_unit_m / delta - 1.0, 0.0, 5e-4);
  EXPECT_GT(std::fabs(f.table[3].residual_units), 20.0);
  // Without the LMedS step the outliers would have pulled r0 away: check with the cutoff off.
  RangeFitOptions off;
  off.lmeds_cutoff = 1e9;
  EXPECT_GT(std::fabs(fitRange(s, off).standoff_units - r0), 2.0);
}

TEST(FitRange, DegenerateInputsAreRefused) {
  std::vector<RangeSample> one = {{3.0, 800.0}, {3.0, 801.0}, {3.0, 799.0}, {3.0, 800.0}};
  expectThrowWith<DegenerateError>([&] { fitRange(one); }, "one distance");
  std::vector<RangeSample> two = {{3.0, 800.0}, {4.0, 1284.0}, {4.0, 1285.0}};
  expectThrowWith<DegenerateError>([&] { fitRange(two); }, "at least 3 distinct distances, got 2");
  std::vector<RangeSample> nan = {{3.0, 800.0}, {4.0, std::nan("")}, {5.0, 1700.0}};
  EXPECT_THROW(fitRange(nan), InputError);
  std::vector<RangeSample> neg = {{-3.0, 800.0}, {4.0, 1200.0}, {5.0, 1700.0}};
  expectThrowWith<InputError>([&] { fitRange(neg); }, "expected > 0");
  std::vector<RangeSample> down = {{3.0, 900.0}, {4.0, 800.0}, {5.0, 700.0}, {6.0, 600.0}};
  expectThrowWith<DegenerateError>([&] { fitRange(down); }, "slope");
  EXPECT_THROW(calibrateRange({}, truthParams()), DegenerateError);
}

TEST(CalibrateRange, NoiseFreeImagesAtTheTrueCentrePixelGiveTheTruth) {
  const ScannerParams truth = truthParams();
  const Dataset d = makeDataset(truth, truth, noNoise(), 1, 1);
  RangeCalibrationOptions opt;
  opt.window = 1;  // the centre pixel itself: no window curvature
  const RangeCalibrationResult r = calibrateRange(d.sets, truth, opt);
  EXPECT_NEAR(r.centre_col, 255.5 + deg2rad(-3.89) / truth.h_fov_rad * 511.0, 1e-9);  // colFromAlpha(0)
  // The nearest pixel is up to half a pixel (0.06 deg) off axis: R = z / cos, 5e-7 relative.
  EXPECT_NEAR(r.fit.standoff_units, truth.standoff_units, 0.01);
  EXPECT_NEAR(r.fit.range_unit_m / truth.range_unit_m - 1.0, 0.0, 1e-6);
  EXPECT_EQ(r.samples.size(), 14u);
}

TEST(CentreMedianOnAxis, NoiseFreeWindowReducesToTheCentreRayRange) {
  // A board perpendicular to the centre ray at z: every pixel's point has depth z, so the centre
  // ray would read z / delta - r0, while each window pixel reads longer.
  const ScannerParams truth = truthParams();
  const ScannerModel m(truth);
  std::mt19937 rng(3);
  const auto [cr, cc] = centrePixel(truth);
  for (const double z : {1.7, 5.0, 9.3}) {
    const double axis = z / truth.range_unit_m - truth.standoff_units;
    // Centres on the ray's nearest pixel and 40 px off it; windows 1 to 21.
    for (const double off : {0.0, 40.0}) {
      const RangeImage img = planeImage(m, perpendicularPlane(z), noNoise(), rng, {{cr + off, cc - off}}, 12);
      for (const int w : {1, 7, 21}) {
        const AxisMedian a = centreMedianOnAxis(img, m, cr + off, cc - off, w);
        EXPECT_NEAR(a.range_units, axis, 1e-8 * axis) << "z " << z << " off " << off << " window " << w;
        EXPECT_DOUBLE_EQ(a.raw_median_units, centreMedian(img, cr + off, cc - off, w));
        // Independently: the excess of a pixel theta off the ray is about (r + r0) (1/cos theta - 1).
        EXPECT_GT(a.raw_median_units, axis);
        if (off > 0) {
          const PixelRay ray = m.ray(std::lround(cr + off), std::lround(cc - off));
          const double expect = (axis + truth.standoff_units) * (1.0 / ray.direction.z() - 1.0);
          EXPECT_NEAR(a.excess_units, expect, 0.05 * expect + 0.01) << "z " << z << " window " << w;
        }
      }
    }
  }
  // Noisy whole-unit ranges (2 mm, about one unit): over 400 images the reduced median is unbiased
  // (mean error within 3 standard errors of 0), the plain median is high by the window's mean
  // excess (about 0.08 unit at 9.3 m with 0.12 deg pixels).
  {
    const double z = 9.3, axis = z / truth.range_unit_m - truth.standoff_units;
    double sum_axis = 0, sum2_axis = 0, sum_raw = 0, sum_excess = 0;
    const int n = 400;
    for (int k = 0; k < n; ++k) {
      const RangeImage img = planeImage(m, perpendicularPlane(z), Noise{}, rng, {{cr, cc}}, 3);
      const AxisMedian a = centreMedianOnAxis(img, m, cr, cc);
      sum_axis += a.range_units - axis;
      sum2_axis += (a.range_units - axis) * (a.range_units - axis);
      sum_raw += a.raw_median_units - axis;
      double e = 0;
      for (int dr = -3; dr <= 3; ++dr)
        for (int dc = -3; dc <= 3; ++dc) {
          const PixelRay ray = m.ray(std::lround(cr) + dr, std::lround(cc) + dc);
          e += (axis + truth.standoff_units) * (1.0 / ray.direction.z() - 1.0) / 49.0;
        }
      sum_excess += e;
    }
    const double mean = sum_axis / n, se = std::sqrt((sum2_axis / n - mean * mean) / (n - 1));
    EXPECT_LT(std::fabs(mean), 3 * se) << "mean " << mean << " se " << se;
    EXPECT_GT(sum_excess / n, 6 * se);
    EXPECT_NEAR(sum_raw / n, sum_excess / n, 3 * se);
  }
  // The excess is zero on the centre ray itself (alpha = beta = 0 at an integer pixel).
  ScannerParams centred = truth;
  centred.rows = centred.cols = 511;  // odd: the middle pixel is on the ray
  centred.h_offset_rad = centred.v_offset_rad = 0.0;
  const ScannerModel mc(centred);
  EXPECT_NEAR(axisExcessUnits(mc, 255, 255, 2000.0), 0.0, 1e-9);
  EXPECT_GT(axisExcessUnits(mc, 255, 265, 2000.0), 0.0);
}

TEST(CalibrateRange, WindowMedianReducedToTheAxisRemovesTheDeltaBias) {
  // Noise-free, unrounded 7x7 windows around the centre pixel: with the reduction the fit gives
  // the truth; the paper's plain median reads the oblique beams' longer ranges, a slope too steep
  // by about the window's mean theta^2 / 2 (a few 1e-5 with 0.12 deg pixels).
  const ScannerParams truth = truthParams();
  const Dataset d = makeDataset(truth, truth, noNoise(), 1, 1);
  const RangeCalibrationResult r = calibrateRange(d.sets, truth);
  EXPECT_NEAR(r.fit.range_unit_m / truth.range_unit_m - 1.0, 0.0, 1e-9);
  EXPECT_NEAR(r.fit.standoff_units, truth.standoff_units, 1e-5);
  for (const RangeSample& s : r.samples) EXPECT_LT(s.axis_correction_units, 0.0);
  RangeCalibrationOptions plain;
  plain.reduce_to_axis = false;
  const RangeCalibrationResult q = calibrateRange(d.sets, truth, plain);
  const double pitch = truth.h_fov_rad / (truth.cols - 1);
  // Window offsets -3..3 px plus the centre's fraction: mean theta^2 / 2 >= 8 pitch^2 / 2 in all.
  const double bias = q.fit.range_unit_m / truth.range_unit_m - 1.0;
  EXPECT_LT(bias, -0.5 * 4.0 * pitch * pitch);
  EXPECT_GT(bias, -4.0 * 4.0 * pitch * pitch);
  for (const RangeSample& s : q.samples) EXPECT_EQ(s.axis_correction_units, 0.0);
}

TEST(CalibrateAlternating, ConvergesFromWrongOffsetsAndMeetsTheTolerances) {
  const ScannerParams truth = truthParams(), start = startParams();
  const Dataset d = makeDataset(truth, start, Noise{}, 2024);
  const AlternatingResult a = calibrateAlternating(d.sets, d.targets, start);
  ASSERT_TRUE(a.converged);
  ASSERT_GE(a.rounds.size(), 2u);
  // Round 1 used the wrong centre pixel (H0 = V0 = 0), the last one the true one.
  const auto tc = centrePixel(truth);
  EXPECT_GT(std::fabs(a.rounds.front().centre_col - tc.second), 20.0);
  EXPECT_NEAR(a.rounds.back().centre_col, tc.second, 0.5);
  EXPECT_NEAR(a.rounds.back().centre_row, tc.first, 0.5);
  // The wrong pixel looks 3.9 deg off axis, so its ranges read z / cos(alpha) and the slope is
  // 0.25 % steep: delta comes out 0.25 % short in round 1.
  EXPECT_NEAR(a.rounds.front().range_unit_m / truth.range_unit_m - 1.0, std::cos(truth.h_offset_rad) * std::cos(truth.v_offset_rad) - 1.0, 3e-4);
  const ScannerParams& p = a.params;
  EXPECT_NEAR(p.standoff_units, truth.standoff_units, 1.0);
  EXPECT_NEAR(p.range_unit_m / truth.range_unit_m - 1.0, 0.0, 5e-4);
  EXPECT_NEAR(rad2deg(p.h_fov_rad), rad2deg(truth.h_fov_rad), 0.05);
  EXPECT_NEAR(rad2deg(p.v_fov_rad), rad2deg(truth.v_fov_rad), 0.05);
  EXPECT_NEAR(rad2deg(p.h_offset_rad), rad2deg(truth.h_offset_rad), 0.02);
  EXPECT_NEAR(rad2deg(p.v_offset_rad), rad2deg(truth.v_offset_rad), 0.02);
  // The errors are consistent with the reported standard errors.
  EXPECT_LT(std::fabs(p.standoff_units - truth.standoff_units), 5 * a.range.fit.standoff_sigma_units);
  EXPECT_LT(std::fabs(p.range_unit_m - truth.range_unit_m), 5 * a.range.fit.range_unit_sigma_m);
  EXPECT_LT(std::fabs(p.h_fov_rad - truth.h_fov_rad), 5 * a.fov.h_fov_sigma);
  EXPECT_EQ(a.range.fit.inliers, 14);
}
