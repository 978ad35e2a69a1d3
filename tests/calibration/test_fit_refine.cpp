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
  // Observation groups: chi^2 adds up to the cost, redundancies to m - n; each group's
  // chi^2 / dof is near 1 when its sigma is right; the sampled pixels are listed per plane.
  ASSERT_GE(r.groups.size(), 3u);
  double chi2 = 0, red = 0;
  std::size_t m = 0;
  for (const ObservationGroup& g : r.groups) {
    chi2 += g.chi2;
    red += g.redundancy;
    m += g.residuals;
    EXPECT_GT(g.redundancy, 0.0) << g.name;
    EXPECT_LE(g.redundancy, static_cast<double>(g.residuals)) << g.name;
  }
  EXPECT_EQ(m, r.residuals);
  EXPECT_NEAR(chi2, 2 * r.cost_final, 1e-9 * chi2);
  EXPECT_NEAR(red, static_cast<double>(r.residuals - r.unknowns), 1e-6 * red);
  EXPECT_NEAR(std::sqrt(chi2 / red), r.sigma0, 1e-9);
  EXPECT_EQ(r.groups[0].name, "target pixels");
  EXPECT_EQ(r.groups[0].residuals, 2 * d.targets.size());
  ASSERT_EQ(r.covariance.rows(), static_cast<Eigen::Index>(r.estimated.size()));
  for (std::size_t k = 0; k < r.estimated.size(); ++k)
    for (const RefinedParameter& e : r.parameters)
      if (e.which == r.estimated[k]) {
        EXPECT_NEAR(std::sqrt(r.covariance(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k))), e.sigma,
                    1e-12 * e.sigma);
      }
  ASSERT_EQ(r.planes.size(), planes.size());
  EXPECT_EQ(r.planes[0].samples.size(), static_cast<std::size_t>(r.planes[0].points));
  for (std::size_t i : r.planes[0].samples) EXPECT_TRUE(planes[0].image.valid[i]);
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

TEST(Refinement, ImagesSharingAMeasuredDistanceGiveOneObservationAndGroupsAddUp) {
  // Every plane imaged twice at one position: both images carry the same measured z_m, so they
  // share its error and must give one distance observation, not two.
  const ScannerParams truth = truthParams();
  std::mt19937 rng(11);
  const std::vector<FovTarget> targets = makeTargets(ScannerModel(truth), Noise{}, rng);
  const std::vector<PlaneObservation> once = refinementPlanes(truth, Noise{}, rng);
  const std::vector<PlaneObservation> again = refinementPlanes(truth, Noise{}, rng);
  std::vector<PlaneObservation> twice = once;
  for (std::size_t k = 0; k < again.size(); ++k) {
    PlaneObservation second = again[k];
    second.name += "-second";
    second.distance_m = once[k].distance_m;  // the same tape reading
    twice.push_back(second);
  }
  RefineOptions o;
  o.candidates = {RefineParam::HFov, RefineParam::VFov, RefineParam::HOffset, RefineParam::VOffset,
                  RefineParam::Standoff, RefineParam::RangeUnit};
  const std::vector<const std::vector<PlaneObservation>*> cases = {&once, &twice};
  for (const std::vector<PlaneObservation>* planes : cases) {
    const RefineResult r = refineCalibration(targets, *planes, truth, o);
    ASSERT_TRUE(r.converged) << r.status;
    ASSERT_EQ(r.groups.size(), 4u);
    EXPECT_EQ(r.groups[0].name, "target pixels");
    EXPECT_EQ(r.groups[0].residuals, 2 * targets.size());
    EXPECT_EQ(r.groups[1].name, "target ranges");
    EXPECT_EQ(r.groups[1].residuals, targets.size());
    EXPECT_EQ(r.groups[3].name, "plane distances");
    EXPECT_EQ(r.groups[3].residuals, once.size()) << planes->size() << " images at " << once.size() << " positions";
    // The redundancies split the degrees of freedom m - n exactly; chi^2 adds up to 2 * cost.
    double red = 0, chi2 = 0;
    std::size_t m = 0;
    for (const RefineGroup& g : r.groups) {
      red += g.redundancy;
      chi2 += g.chi2;
      m += g.residuals;
      EXPECT_GT(g.redundancy, 0.0) << g.name;
    }
    EXPECT_EQ(m, r.residuals);
    EXPECT_NEAR(red, static_cast<double>(r.residuals - r.unknowns), 1e-6 * static_cast<double>(r.residuals));
    EXPECT_NEAR(chi2, 2.0 * r.cost_final, 1e-9 * chi2);
    // The sigmas given are the noise made (rounding of the whole-unit ranges included), but range
    // noise lies along the ray and a point-to-plane residual sees only its |cos| share: over this
    // 61 x 38 deg field of view the plane points' variance factor is about 0.84, not 1.
    EXPECT_GT(r.groups[2].variance_factor, 0.75) << r.groups[2].residuals << " plane points";
    EXPECT_LT(r.groups[2].variance_factor, 0.95) << r.groups[2].residuals << " plane points";
  }
}
