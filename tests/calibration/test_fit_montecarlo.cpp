// Monte Carlo check of the calibration's error model: over seeded trials of the realistic data
// set (14 distances x 4 images, 36 targets at 3-7 m, 2 mm range / 1 mm survey / 0.1 px noise),
// the estimates must be unbiased and their spread must match the sigmas the covariances predict.
// A smoke test with a fixed seed set whose outcome is known: CTest runs 40 trials (seeds
// 5000-5039); every parameter is estimated in every trial, and every ratio observed SD / RMS
// predicted sigma lies in [0.72, 1.07] for those seeds. The bound [0.7, 1.4] therefore fails a
// sigma wrong by a factor of two for any parameter (its ratio would be >= 1.44 or <= 0.54).
// RANGENAV_MC_TRIALS=N runs N trials (seeds 5000 on) and prints the table. The full study over
// simulated data sets of three cameras is bench/calibration_study.cpp (docs/calibration.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <string>

#include "calibration/RangeCalibration.hpp"
#include "calibration/Refinement.hpp"
#include "test_fit_synthetic.hpp"

using namespace rangenav;
using namespace rangenav::testfit;

namespace {

constexpr int kTrials = 40;

int trialCount() {
  const char* env = std::getenv("RANGENAV_MC_TRIALS");
  if (!env) return kTrials;
  const int n = std::atoi(env);
  return n >= 3 ? n : kTrials;
}

struct Stat {
  std::vector<double> err;    // estimate - truth [unit]
  std::vector<double> sigma;  // predicted standard error [unit]
};

/// Display scale and unit of a parameter for the table.
std::pair<double, const char*> display(const std::string& name) {
  if (name == "r0") return {1.0, "units"};
  if (name == "delta") return {1e6, "um"};
  if (name == "h1" || name == "h2" || name == "l") return {1e3, "mm"};
  return {180.0 / kPi, "deg"};
}

}  // namespace

TEST(MonteCarlo, EstimatesAreUnbiasedAndSigmasMatchTheSpread) {
  const int trials = trialCount();
  const bool long_mode = std::getenv("RANGENAV_MC_TRIALS") != nullptr;
  const ScannerParams truth = truthParams(), start = startParams();
  std::map<std::string, Stat> stats;  // "closed H", "refined r0", ...
  std::vector<std::string> order;
  auto add = [&](const std::string& key, double err, double sigma) {
    if (!stats.count(key)) order.push_back(key);
    stats[key].err.push_back(err);
    stats[key].sigma.push_back(sigma);
  };
  for (int t = 0; t < trials; ++t) {
    const unsigned seed = 5000u + static_cast<unsigned>(t);
    // The distances move by up to 10 cm between trials, as they would between experiments: at
    // fixed distances the rounding pattern of the medians would repeat and not average out.
    const Dataset d = makeDataset(truth, start, Noise{}, seed, 4, 0.1);
    const AlternatingResult a = calibrateAlternating(d.sets, d.targets, start);
    ASSERT_TRUE(a.converged) << "trial " << t;
    add("closed r0", a.params.standoff_units - truth.standoff_units, a.range.fit.standoff_sigma_units);
    add("closed delta", a.params.range_unit_m - truth.range_unit_m, a.range.fit.range_unit_sigma_m);
    add("closed H", a.params.h_fov_rad - truth.h_fov_rad, a.fov.h_fov_sigma);
    add("closed V", a.params.v_fov_rad - truth.v_fov_rad, a.fov.v_fov_sigma);
    add("closed H0", a.params.h_offset_rad - truth.h_offset_rad, a.fov.h_offset_sigma);
    add("closed V0", a.params.v_offset_rad - truth.v_offset_rad, a.fov.v_offset_sigma);

    std::mt19937 rng(seed + 100000u);
    const std::vector<PlaneObservation> planes = refinementPlanes(truth, Noise{}, rng);
    const RefineResult r = refineCalibration(d.targets, planes, a.params);  // sigmas = the noise above
    ASSERT_TRUE(r.converged) << "trial " << t << ": " << r.status;
    // The same parameters in every trial: the paper's six and the mirror geometry but l.
    const std::vector<RefineParam> expected = {RefineParam::HFov,     RefineParam::VFov,    RefineParam::HOffset,
                                               RefineParam::VOffset,  RefineParam::Standoff, RefineParam::RangeUnit,
                                               RefineParam::H2,       RefineParam::H1,       RefineParam::NodAngle};
    EXPECT_EQ(r.estimated, expected) << "trial " << t;
    for (const RefinedParameter& p : r.parameters)
      if (p.estimated) add("refined " + p.name, p.value - getParam(truth, p.which), p.sigma);
  }

  const double ratio_lo = 0.7, ratio_hi = 1.4;
  if (long_mode) {
    std::printf("Monte Carlo, %d trials; ratio = observed SD / RMS predicted sigma, allowed [%.2f, %.2f]\n", trials,
                ratio_lo, ratio_hi);
    std::printf("%-15s %6s %12s %12s %12s %7s %7s\n", "parameter", "unit", "bias", "obs SD", "pred sigma", "ratio",
                "bias/se");
  }
  for (const std::string& key : order) {
    const Stat& s = stats.at(key);
    const double n = static_cast<double>(s.err.size());
    EXPECT_EQ(s.err.size(), static_cast<std::size_t>(trials)) << key << ": not estimated in every trial";
    double mean = 0, ss = 0, sp = 0;
    for (double e : s.err) mean += e / n;
    for (double e : s.err) ss += (e - mean) * (e - mean);
    for (double g : s.sigma) sp += g * g / n;
    const double sd = std::sqrt(ss / (n - 1)), pred = std::sqrt(sp);
    const double ratio = sd / pred, bias_se = mean / (pred / std::sqrt(n));
    if (long_mode) {
      const auto [scale, unit] = display(key.substr(key.find(' ') + 1));
      std::printf("%-15s %6s %12.5f %12.5f %12.5f %7.2f %7.2f\n", key.c_str(), unit, mean * scale, sd * scale,
                  pred * scale, ratio, bias_se);
    }
    EXPECT_GT(ratio, ratio_lo) << key;
    EXPECT_LT(ratio, ratio_hi) << key;
    EXPECT_LT(std::fabs(bias_se), 4.0) << key << ": bias " << mean;
  }
  EXPECT_EQ(order.size(), 15u);  // six closed-form + nine refined parameters
}
