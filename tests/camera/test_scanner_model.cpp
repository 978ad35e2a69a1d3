#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "camera/ConversionTable.hpp"
#include "camera/ModelConfig.hpp"
#include "camera/ScannerModel.hpp"
#include "core/Error.hpp"
#include "core/Geometry.hpp"

using namespace rangenav;

TEST(MirrorModel, CentrePixelHasZeroInternalPathAndZEqualsPathLength) {
  for (const auto& name : profileNames()) {
    ScannerParams p = profile(name);
    p.h_offset_rad = p.v_offset_rad = 0.0;  // centre of the image is then alpha = beta = 0
    const ScannerModel m(p);
    const double c = (p.rows - 1) / 2.0;
    const PixelRay r = m.ray(c, c);
    EXPECT_NEAR(r.internal_path_m, 0.0, 1e-15) << name;
    EXPECT_NEAR(r.origin.norm(), 0.0, 1e-15) << name;
    for (double raw : {0.0, 100.0, 2000.0, 4095.0}) {
      const Eigen::Vector3d q = m.toPoint(c, c, raw);
      EXPECT_NEAR(q.z(), (raw + p.standoff_units) * p.range_unit_m, 1e-12) << name;
      EXPECT_NEAR(q.x(), 0.0, 1e-15);
      EXPECT_NEAR(q.y(), 0.0, 1e-15);
    }
  }
}

TEST(MirrorModel, PaperNotesCheckValues) {
  const ScannerModel m(profile("segcomp-perceptron"));
  const Eigen::Vector3d c = m.toPoint(255.5, 255.5, 2000);
  EXPECT_NEAR(c.x(), 0.0, 1e-8);
  EXPECT_NEAR(c.y(), 0.0, 1e-8);
  EXPECT_NEAR(c.z(), 5.72739508, 1e-8);
  const Eigen::Vector3d p = m.toPoint(0, 0, 2000);
  EXPECT_NEAR(p.x(), 2.51566426, 1e-8);
  EXPECT_NEAR(p.y(), 1.61822427, 1e-8);
  EXPECT_NEAR(p.z(), 4.89421675, 1e-8);
}

TEST(MirrorModel, ExitPointFollowsEquationThree) {
  // Independent evaluation of docs/camera-model.md §1 at one angle pair.
  const ScannerParams p = profile("perceptron5000-paper");
  const ScannerModel m(p);
  const double a = deg2rad(20.0), b = deg2rad(-10.0);
  const PixelRay r = m.rayFromAngles(a, b);
  const double dz = -0.030 * (1 - std::cos(a)) / std::tan(deg2rad(45));
  const double y0 = dz * std::tan(deg2rad(45) + b / 2);
  const double x0 = (0.055 + y0) * std::tan(a);
  EXPECT_NEAR(r.origin.x(), x0, 1e-15);
  EXPECT_NEAR(r.origin.y(), y0, 1e-15);
  EXPECT_NEAR(r.origin.z(), dz, 1e-15);
  EXPECT_NEAR(r.internal_path_m, (-0.055 + dz) + std::hypot(x0, 0.055 + y0), 1e-15);
  EXPECT_NEAR(r.direction.norm(), 1.0, 1e-15);
}

TEST(MirrorModel, AngleConventions) {
  ScannerParams p = profile("segcomp-perceptron");
  p.angle_step = AngleStep::Intervals;
  const ScannerModel mi(p);
  EXPECT_NEAR(mi.alpha(0), p.h_fov_rad / 2, 1e-15);
  EXPECT_NEAR(mi.alpha(p.cols - 1), -p.h_fov_rad / 2, 1e-15);
  EXPECT_NEAR(mi.beta(0), p.v_fov_rad / 2, 1e-15);
  p.angle_step = AngleStep::Pixels;
  const ScannerModel mp(p);
  EXPECT_NEAR(mp.alpha(0), p.h_fov_rad * 255.5 / 512, 1e-15);
  EXPECT_NEAR(mp.alpha(-0.5), p.h_fov_rad / 2, 1e-15);
  // Fractional pixels are linear in between.
  EXPECT_NEAR(mp.alpha(10.25), 0.75 * mp.alpha(10) + 0.25 * mp.alpha(11), 1e-15);
  EXPECT_NEAR(mp.colFromAlpha(mp.alpha(123.375)), 123.375, 1e-12);
  EXPECT_NEAR(mp.rowFromBeta(mp.beta(77.125)), 77.125, 1e-12);
}

TEST(MirrorModel, OffsetsShiftTheCentreFovPixel) {
  const ScannerParams p = profile("perceptron5000-paper");
  const ScannerModel m(p);
  const double col0 = m.colFromAlpha(0.0), row0 = m.rowFromBeta(0.0);
  EXPECT_NEAR(m.alpha(col0), 0.0, 1e-15);
  EXPECT_LT(col0, 255.5);  // H0 < 0 puts alpha = 0 left of centre... of the column axis
  EXPECT_NEAR(col0, 255.5 + p.h_offset_rad * 511 / p.h_fov_rad, 1e-9);
  EXPECT_NEAR(row0, 255.5 + p.v_offset_rad * 511 / p.v_fov_rad, 1e-9);
}

TEST(SimplifiedModels, SphericalFormulas) {
  ScannerParams p = profile("segcomp-perceptron");
  p.model = ModelKind::Orthogonal;
  const ScannerModel o(p);
  p.model = ModelKind::AzimuthElevation;
  const ScannerModel ae(p);
  const double row = 40.5, col = 400.25, raw = 1234;
  const double a = o.alpha(col), b = o.beta(row), R = (raw + p.standoff_units) * p.range_unit_m;
  const Eigen::Vector3d po = o.toPoint(row, col, raw);
  EXPECT_NEAR(po.x(), R * std::sin(a), 1e-12);
  EXPECT_NEAR(po.y(), R * std::cos(a) * std::sin(b), 1e-12);
  EXPECT_NEAR(po.z(), R * std::cos(a) * std::cos(b), 1e-12);
  const Eigen::Vector3d pa = ae.toPoint(row, col, raw);
  EXPECT_NEAR(pa.x(), R * std::cos(b) * std::sin(a), 1e-12);
  EXPECT_NEAR(pa.y(), R * std::sin(b), 1e-12);
  EXPECT_NEAR(pa.z(), R * std::cos(b) * std::cos(a), 1e-12);
}

// forward o inverse round trip over every pixel of both profiles and all three models.
TEST(ScannerModel, InverseRoundTripEveryPixel) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ur(0.0, 4095.0);
  for (const auto& name : profileNames()) {
    for (ModelKind k : {ModelKind::Mirror, ModelKind::Orthogonal, ModelKind::AzimuthElevation}) {
      ScannerParams p = profile(name);
      p.model = k;
      const ScannerModel m(p);
      double worst_m = 0.0, worst_px = 0.0;
      for (int row = 0; row < p.rows; ++row) {
        for (int col = 0; col < p.cols; ++col) {
          const double raw = ur(rng);
          const Eigen::Vector3d x = m.toPoint(row, col, raw);
          const PixelCoordinate pc = m.fromPoint(x);
          const Eigen::Vector3d back = m.toPoint(pc.row, pc.col, pc.range_units);
          worst_m = std::max(worst_m, (back - x).norm());
          worst_px = std::max({worst_px, std::fabs(pc.row - row), std::fabs(pc.col - col)});
          ASSERT_TRUE(pc.in_image);
          ASSERT_NEAR(pc.range_units, raw, 1e-6);
        }
      }
      EXPECT_LT(worst_m, 1e-9) << name << " " << toString(k);
      EXPECT_LT(worst_px, 1e-6) << name << " " << toString(k);
    }
  }
}

TEST(ScannerModel, InverseRejectsPointsBehind) {
  const ScannerModel m(profile("segcomp-perceptron"));
  EXPECT_THROW(m.fromPoint(Eigen::Vector3d(0, 0, -1)), DegenerateError);
  EXPECT_THROW(m.fromPoint(Eigen::Vector3d(0, 0, std::nan(""))), DegenerateError);
}

TEST(ConversionTable, MatchesDirectEvaluation) {
  for (const auto& name : profileNames()) {
    const ScannerModel m(profile(name));
    RangeImage img(m.params().rows, m.params().cols);
    std::mt19937 rng(3);
    std::uniform_int_distribution<int> ur(0, 4095);
    for (std::size_t i = 0; i < img.size(); ++i) {
      img.range[i] = ur(rng);
      img.valid[i] = (i % 17) != 0;
    }
    const ConversionTable lut(m);
    OrganizedCloud a, b;
    lut.convert(img, a);
    convertDirect(m, img, b);
    ASSERT_EQ(a.size(), b.size());
    double worst = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!img.valid[i]) {
        EXPECT_TRUE(std::isnan(a.points[i].x) && std::isnan(a.points[i].y) && std::isnan(a.points[i].z));
        continue;
      }
      worst = std::max<double>(worst, std::fabs(a.points[i].x - b.points[i].x));
      worst = std::max<double>(worst, std::fabs(a.points[i].y - b.points[i].y));
      worst = std::max<double>(worst, std::fabs(a.points[i].z - b.points[i].z));
    }
    EXPECT_LT(worst, 5e-6) << name;  // float storage of a ~10 m quantity
    EXPECT_EQ(a.validCount(), img.validCount());
  }
}

// Every compiled-in kernel (scalar, SSE2, AVX2+FMA when the CPU has it) against the per-pixel
// model, on odd image widths so that each SIMD loop leaves a scalar tail, for all three models.
TEST(ConversionTable, EveryKernelMatchesDirectEvaluationIncludingTheTail) {
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> ur(0, 4095);
  int kernels_run = 0;
  for (const ModelKind kind : {ModelKind::Mirror, ModelKind::Orthogonal, ModelKind::AzimuthElevation}) {
    for (const int cols : {2, 7, 13, 37}) {
      ScannerParams p = profile("perceptron5000-paper");
      p.model = kind;
      p.rows = 6;
      p.cols = cols;
      const ScannerModel m(p);
      RangeImage img(p.rows, p.cols);
      img.intensity.resize(img.size());
      for (std::size_t i = 0; i < img.size(); ++i) {
        img.range[i] = ur(rng);
        img.valid[i] = (ur(rng) % 5) != 0;
        img.intensity[i] = ur(rng) % 256;
      }
      OrganizedCloud ref;
      convertDirect(m, img, ref);
      const ConversionTable lut(m);
      for (const ConvertKernel k : {ConvertKernel::Scalar, ConvertKernel::Sse2, ConvertKernel::Avx2, ConvertKernel::Auto}) {
        if (!convertKernelSupported(k)) {
          EXPECT_THROW(lut.convert(img, k), InputError);
          continue;
        }
        ++kernels_run;
        const OrganizedCloud c = lut.convert(img, k);
        ASSERT_EQ(c.size(), ref.size());
        for (std::size_t i = 0; i < c.size(); ++i) {
          const std::string where = std::string(toString(k)) + " " + toString(kind) + " cols " +
                                    std::to_string(cols) + " pixel " + std::to_string(i);
          EXPECT_EQ(c.points[i].intensity, ref.points[i].intensity) << where;
          if (!img.valid[i]) {
            EXPECT_TRUE(std::isnan(c.points[i].x) && std::isnan(c.points[i].y) && std::isnan(c.points[i].z)) << where;
            continue;
          }
          EXPECT_NEAR(c.points[i].x, ref.points[i].x, 5e-6) << where;
          EXPECT_NEAR(c.points[i].y, ref.points[i].y, 5e-6) << where;
          EXPECT_NEAR(c.points[i].z, ref.points[i].z, 5e-6) << where;
        }
      }
    }
  }
  EXPECT_GE(kernels_run, 12 * 3);  // scalar, SSE2 and Auto are always there on x86-64
}

TEST(ConversionTable, RejectsWrongImageSize) {
  const ScannerModel m(profile("segcomp-perceptron"));
  const ConversionTable lut(m);
  RangeImage img(100, 512);
  OrganizedCloud c;
  EXPECT_THROW(lut.convert(img, c), InputError);
}
