// Joint refinement: exact recovery, recovery under noise from the closed-form start, the
// identifiability rule and bad inputs, on seeded synthetic targets and plane images.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "calibration/Refinement.hpp"
#include "core/Error.hpp"
#include "test_fit_synthetic.hpp"

using namespace rangenav;
using namespace rangenav::testfit;

namespace {

const RefinedParameter& param(const RefineResult& r, RefineParam p) {
  for (const auto& q : r.parameters)
    if (q.which == p) return q;
  throw std::runtime_error("parameter not in result");
}

}  // namespace

TEST(Refinement, ParameterNamesAndAccessorsRoundTrip) {
  ScannerParams p = truthParams();
  double v = 1.0;
  for (RefineParam q : allRefineParams()) {
    setParam(p, q, v);
    EXPECT_EQ(getParam(p, q), v) << toString(q);
    EXPECT_FALSE(unitOf(q).empty());
    v += 1.0;
  }
  EXPECT_EQ(toString(RefineParam::Standoff), "r0");
  EXPECT_EQ(unitOf(RefineParam::Standoff), "range units");
}

TEST(Refinement, NoiseFreeDataAreRecoveredExactlyAndLIsHeldFixed) {
  const ScannerParams truth = truthParams();
  std::mt19937 rng(7);
  const std::vector<FovTarget> targets = makeTargets(ScannerModel(truth), noNoise(), rng);
  const std::vector<PlaneObservation> planes = refinementPlanes(truth, noNoise(), rng);
  ScannerParams start = truth;
  start.h_fov_rad += deg2rad(0.1);
  start.v_fov_rad -= deg2rad(0.1);
  start.h_offset_rad += deg2rad(0.05);
  start.v_offset_rad -= deg2rad(0.05);
  start.standoff_units += 2.0;
  start.range_unit_m *= 1.0005;
  start.h2_m += 0.003;
  const RefineResult r = refineCalibration(targets, planes, start);
  EXPECT_TRUE(r.converged) << r.status;
  // l only ever appears as r0 * delta - l: exactly confounded with r0, so it is held fixed.
  const RefinedParameter& l = param(r, RefineParam::L);
  EXPECT_FALSE(l.estimated);
  EXPECT_FALSE(l.held_reason.empty());
  EXPECT_EQ(l.value, start.l_m);
  for (RefineParam q : {RefineParam::HFov, RefineParam::VFov, RefineParam::HOffset, RefineParam::VOffset,
                        RefineParam::Standoff, RefineParam::RangeUnit, RefineParam::H2}) {
    const RefinedParameter& e = param(r, q);
    ASSERT_TRUE(e.estimated) << e.name << ": " << e.held_reason;
    const double tol = q == RefineParam::Standoff ? 1e-6 : q == RefineParam::RangeUnit ? 1e-12 : q == RefineParam::H2 ? 1e-8 : 1e-10;
    EXPECT_NEAR(e.value, getParam(truth, q), tol) << e.name;
  }
  EXPECT_LT(r.rms_pixel_px, 1e-6);
  EXPECT_LT(r.rms_plane_m, 1e-8);
  EXPECT_LT(r.cost_final, 1e-10 * r.cost_start);
  // Correlation matrix: symmetric with a unit diagonal.
  ASSERT_EQ(r.correlation.rows(), static_cast<Eigen::Index>(r.estimated.size()));
  for (Eigen::Index a = 0; a < r.correlation.rows(); ++a) {
    EXPECT_NEAR(r.correlation(a, a), 1.0, 1e-12);
    for (Eigen::Index b = 0; b < r.correlation.cols(); ++b) {
      EXPECT_NEAR(r.correlation(a, b), r.correlation(b, a), 1e-12);
      EXPECT_LE(std::fabs(r.correlation(a, b)), 1.0 + 1e-12);
    }
  }
}

TEST(Refinement, NoisyDataFromTheClosedFormStartMeetTheTolerances) {
  const ScannerParams truth = truthParams();
  const Dataset d = makeDataset(truth, startParams(), Noise{}, 99);
  const AlternatingResult closed = calibrateAlternating(d.sets, d.targets, startParams());
  std::mt19937 rng(100);
  const std::vector<PlaneObservation> planes = refinementPlanes(truth, Noise{}, rng);
  const RefineResult r = refineCalibration(d.targets, planes, closed.params);
  EXPECT_TRUE(r.converged) << r.status;
  const ScannerParams& p = r.params;
  EXPECT_NEAR(p.standoff_units, truth.standoff_units, 1.0);
  EXPECT_NEAR(p.range_unit_m / truth.range_unit_m - 1.0, 0.0, 5e-4);
  EXPECT_NEAR(rad2deg(p.h_fov_rad), rad2deg(truth.h_fov_rad), 0.05);
  EXPECT_NEAR(rad2deg(p.v_fov_rad), rad2deg(truth.v_fov_rad), 0.05);
  EXPECT_NEAR(rad2deg(p.h_offset_rad), rad2deg(truth.h_offset_rad), 0.02);
  EXPECT_NEAR(rad2deg(p.v_offset_rad), rad2deg(truth.v_offset_rad), 0.02);
  // Errors are consistent with the reported sigmas, and the weighting is right (s ~ 1).
  for (const RefinedParameter& e : r.parameters) {
    if (!e.estimated) continue;
    EXPECT_GT(e.sigma, 0.0) << e.name;
    EXPECT_LT(std::fabs(e.value - getParam(truth, e.which)), 5 * e.sigma) << e.name;
  }
  EXPECT_GT(r.sigma0, 0.7);
  EXPECT_LT(r.sigma0, 1.4);
  EXPECT_NEAR(r.rms_plane_m, 0.002, 0.0006);
}

TEST(Refinement, ParametersNoObservationDependsOnAreHeldFixed) {
  const ScannerParams truth = truthParams();
  std::mt19937 rng(8);
  std::vector<FovTarget> targets = makeTargets(ScannerModel(truth), Noise{}, rng);
  for (auto& t : targets) t.range_units = std::nan("");  // pixels only: nothing sees r0, delta or l
  RefineOptions opt;
  opt.candidates = {RefineParam::HFov, RefineParam::HOffset, RefineParam::VFov, RefineParam::VOffset,
                    RefineParam::Standoff, RefineParam::RangeUnit, RefineParam::L};
  const RefineResult r = refineCalibration(targets, {}, truth, opt);
  EXPECT_EQ(r.parameters.size(), 7u);
  for (RefineParam q : {RefineParam::Standoff, RefineParam::RangeUnit, RefineParam::L}) {
    EXPECT_FALSE(param(r, q).estimated);
    EXPECT_EQ(param(r, q).held_reason, "no observation depends on it");
  }
  EXPECT_EQ(r.estimated.size(), 4u);
  EXPECT_NEAR(rad2deg(r.params.h_fov_rad), rad2deg(truth.h_fov_rad), 0.05);
}

TEST(Refinement, BadInputsAreRefused) {
  const ScannerParams truth = truthParams();
  std::mt19937 rng(9);
  const std::vector<FovTarget> targets = makeTargets(ScannerModel(truth), Noise{}, rng);
  // A plane seen edge-on (normal along x) does not face the scanner.
  PlaneObservation side;
  side.name = "wall.pcd";
  Plane wall;
  wall.normal = Eigen::Vector3d(1, 0, 0.05).normalized();
  wall.d = 0.5;
  side.image = planeImage(ScannerModel(truth), wall, noNoise(), rng, {}, 0, 8);
  ASSERT_GT(side.image.validCount(), 10u);
  try {
    refineCalibration(targets, {side}, truth);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("wall.pcd"), std::string::npos) << e.what();
  }
  std::vector<FovTarget> two(targets.begin(), targets.begin() + 1);
  EXPECT_THROW(refineCalibration(two, {}, truth), DegenerateError);
  std::vector<FovTarget> behind = targets;
  behind[3].position_m.z() = -2.0;
  EXPECT_THROW(refineCalibration(behind, {}, truth), InputError);
  RefineOptions bad;
  bad.pixel_sigma_px = 0.0;
  EXPECT_THROW(refineCalibration(targets, {}, truth, bad), InputError);
}
