// FOV calibration (paper §2.3.2): exact target angles, the H, V, H0, V0 line fits and their
// errors, on seeded synthetic targets from the forward model.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "calibration/FovCalibration.hpp"
#include "core/Error.hpp"
#include "test_fit_synthetic.hpp"

using namespace rangenav;
using namespace rangenav::testfit;

namespace {

std::vector<FovTarget> fewTargets(const ScannerModel& m, const std::vector<std::pair<double, double>>& pixels) {
  std::vector<FovTarget> out;
  for (const auto& px : pixels) {
    FovTarget t;
    t.id = "p" + std::to_string(out.size());
    t.row = px.first;
    t.col = px.second;
    t.position_m = m.toPoint(t.row, t.col, m.rangeUnits(5.0));
    out.push_back(t);
  }
  return out;
}

}  // namespace

TEST(TargetAngles, InvertTheForwardModelAndAgreeWithFromPoint) {
  const ScannerModel m(truthParams());
  double worst_ap = 0, worst_once = 0;
  for (double a_deg : {-33.0, -20.0, -3.89, 0.0, 12.0, 26.0})
    for (double b_deg : {-19.0, -8.0, 0.0, 5.0, 17.0})
      for (double t : {4.0, 6.5, 9.0}) {
        const double a = deg2rad(a_deg), b = deg2rad(b_deg);
        const PixelRay ray = m.rayFromAngles(a, b);
        const Eigen::Vector3d p = ray.origin + t * ray.direction;
        const TargetAngles ta = targetAngles(p, m.params());
        EXPECT_NEAR(ta.alpha, a, 1e-13);
        EXPECT_NEAR(ta.beta, b, 1e-13);
        EXPECT_LT(ta.iterations, 10);
        // Independent inverse: ScannerModel's Newton solver.
        const PixelCoordinate pc = m.fromPoint(p);
        EXPECT_NEAR(ta.alpha, m.alpha(pc.col), 1e-12);
        EXPECT_NEAR(ta.beta, m.beta(pc.row), 1e-12);
        worst_ap = std::max({worst_ap, std::fabs(ta.alpha_ap - a), std::fabs(ta.beta_ap - b)});
        FovOptions once;
        once.iterate = false;
        const TargetAngles t1 = targetAngles(p, m.params(), once);
        EXPECT_EQ(t1.iterations, 1);
        worst_once = std::max({worst_once, std::fabs(t1.alpha - a), std::fabs(t1.beta - b)});
      }
  // The paper: the virtual foci give angles to about +-0.1 deg for targets at least 4 m away.
  EXPECT_LT(rad2deg(worst_ap), 0.1);
  EXPECT_GT(rad2deg(worst_ap), 1e-4);  // it is an approximation
  // One exact step (the paper's procedure) is far better than the approximation.
  EXPECT_LT(worst_once, worst_ap / 10);
}

TEST(TargetAngles, SphericalModelsHaveClosedFormAngles) {
  for (ModelKind k : {ModelKind::Orthogonal, ModelKind::AzimuthElevation}) {
    ScannerParams p = truthParams();
    p.model = k;
    const ScannerModel m(p);
    const PixelRay ray = m.rayFromAngles(deg2rad(21.0), deg2rad(-13.0));
    const TargetAngles ta = targetAngles(3.0 * ray.direction, p);
    EXPECT_NEAR(rad2deg(ta.alpha), 21.0, 1e-12) << toString(k);
    EXPECT_NEAR(rad2deg(ta.beta), -13.0, 1e-12) << toString(k);
  }
}

TEST(CalibrateFov, NoiseFreeTargetsGiveTheExactFov) {
  const ScannerParams truth = truthParams();
  std::mt19937 rng(3);
  const std::vector<FovTarget> targets = makeTargets(ScannerModel(truth), noNoise(), rng);
  ASSERT_GE(targets.size(), 30u);
  const FovResult r = calibrateFov(targets, startParams());
  EXPECT_NEAR(r.h_fov_rad, truth.h_fov_rad, 1e-12);
  EXPECT_NEAR(r.v_fov_rad, truth.v_fov_rad, 1e-12);
  EXPECT_NEAR(r.h_offset_rad, truth.h_offset_rad, 1e-12);
  EXPECT_NEAR(r.v_offset_rad, truth.v_offset_rad, 1e-12);
  EXPECT_LT(r.rms_px, 1e-9);
  EXPECT_LT(r.h_fov_sigma, 1e-12);
  // Everything but the FOV is carried over from the starting parameters.
  EXPECT_EQ(r.params.standoff_units, startParams().standoff_units);
  EXPECT_EQ(r.params.h_fov_rad, r.h_fov_rad);
}

TEST(CalibrateFov, NoisyTargetsMeetTolerancesAndMatchAnIndependentLineFit) {
  const ScannerParams truth = truthParams();
  std::mt19937 rng(17);
  std::vector<FovTarget> targets = makeTargets(ScannerModel(truth), Noise{}, rng);
  const FovResult r = calibrateFov(targets, startParams());
  EXPECT_NEAR(rad2deg(r.h_fov_rad), rad2deg(truth.h_fov_rad), 0.05);
  EXPECT_NEAR(rad2deg(r.v_fov_rad), rad2deg(truth.v_fov_rad), 0.05);
  EXPECT_NEAR(rad2deg(r.h_offset_rad), rad2deg(truth.h_offset_rad), 0.02);
  EXPECT_NEAR(rad2deg(r.v_offset_rad), rad2deg(truth.v_offset_rad), 0.02);
  // Independent least squares alpha = H0 + H u from the textbook sums, with u from eq. (9).
  const double n = static_cast<double>(r.residuals.size());
  double mu = 0, ma = 0;
  for (const auto& t : r.residuals) mu += (255.5 - t.col) / 511.0 / n, ma += t.alpha / n;
  double suu = 0, sua = 0, rss = 0;
  for (const auto& t : r.residuals) {
    const double u = (255.5 - t.col) / 511.0;
    suu += (u - mu) * (u - mu);
    sua += (u - mu) * (t.alpha - ma);
  }
  const double H = sua / suu, H0 = ma - H * mu;
  for (const auto& t : r.residuals) rss += std::pow(t.alpha - H0 - H * (255.5 - t.col) / 511.0, 2);
  const double s = std::sqrt(rss / (n - 2));
  EXPECT_NEAR(r.h_fov_rad, H, 1e-12);
  EXPECT_NEAR(r.h_offset_rad, H0, 1e-12);
  EXPECT_NEAR(r.h_fov_sigma, s / std::sqrt(suu), 1e-12);
  EXPECT_NEAR(r.h_offset_sigma, s * std::sqrt(1 / n + mu * mu / suu), 1e-12);
  EXPECT_NEAR(r.rms_alpha_deg, rad2deg(std::sqrt(rss / n)), 1e-10);
  // Residuals are sorted worst first.
  for (std::size_t i = 1; i < r.residuals.size(); ++i) EXPECT_GE(r.residuals[i - 1].residual_px, r.residuals[i].residual_px);
  // A mis-identified target (5 px off) heads the list.
  targets[7].col += 5.0;
  const FovResult bad = calibrateFov(targets, startParams());
  EXPECT_EQ(bad.residuals.front().id, targets[7].id);
  EXPECT_GT(bad.residuals.front().residual_px, 3.0);
  EXPECT_LT(bad.residuals.front().col_residual_px, -3.0);  // predicted minus observed
}

TEST(CalibrateFov, DegenerateAndBadTargetsAreRefused) {
  const ScannerModel m(truthParams());
  const ScannerParams s = startParams();
  expectThrowWith<DegenerateError>([&] { calibrateFov(fewTargets(m, {{10, 10}, {300, 400}}), s); },
                                   "at least 3 calibration targets, got 2");
  expectThrowWith<DegenerateError>([&] { calibrateFov(fewTargets(m, {{10, 200}, {300, 200}, {500, 200}}), s); },
                                   "column");
  expectThrowWith<DegenerateError>([&] { calibrateFov(fewTargets(m, {{100, 20}, {100, 200}, {100, 480}}), s); },
                                   "row");
  std::vector<FovTarget> t = fewTargets(m, {{10, 10}, {300, 400}, {200, 100}});
  t[1].position_m.z() = -1.0;
  expectThrowWith<InputError>([&] { calibrateFov(t, s); }, "target 'p1'");
  t = fewTargets(m, {{10, 10}, {300, 400}, {200, 100}});
  t[2].col = std::nan("");
  expectThrowWith<InputError>([&] { calibrateFov(t, s); }, "non-finite");
  t = fewTargets(m, {{10, 10}, {300, 400}, {200, 100}});
  t[0].position_m.x() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(calibrateFov(t, s), InputError);
  EXPECT_THROW(targetAngles(Eigen::Vector3d(1, 1, 0), s), InputError);
}

TEST(CalibrateFov, EveryProfileAndModelIsRecoveredExactlyWithoutNoise) {
  // The 'pixels' angle-step convention (segcomp-perceptron) and the two spherical models.
  for (const std::string& name : profileNames())
    for (ModelKind kind : {ModelKind::Mirror, ModelKind::Orthogonal, ModelKind::AzimuthElevation}) {
      ScannerParams truth = profile(name);
      truth.model = kind;
      truth.h_offset_rad = deg2rad(2.5);
      truth.v_offset_rad = deg2rad(-1.5);
      std::mt19937 rng(21);
      const std::vector<FovTarget> targets = makeTargets(ScannerModel(truth), noNoise(), rng);
      ScannerParams start = truth;
      start.h_fov_rad *= 0.97;
      start.v_fov_rad *= 1.02;
      start.h_offset_rad = start.v_offset_rad = 0.0;
      const FovResult r = calibrateFov(targets, start);
      EXPECT_NEAR(r.h_fov_rad, truth.h_fov_rad, 1e-12) << name << " " << toString(kind);
      EXPECT_NEAR(r.v_fov_rad, truth.v_fov_rad, 1e-12) << name << " " << toString(kind);
      EXPECT_NEAR(r.h_offset_rad, truth.h_offset_rad, 1e-12) << name << " " << toString(kind);
      EXPECT_NEAR(r.v_offset_rad, truth.v_offset_rad, 1e-12) << name << " " << toString(kind);
    }
}
