// Monte Carlo check of the calibration's error model: over seeded trials of the realistic data
// set (14 distances x 4 images, 36 targets at 3-7 m, 2 mm range / 1 mm survey / 0.1 px noise),
// the estimates must be unbiased and their spread must match the sigmas the covariances predict.
// CTest runs 8 trials with bounds a correct error model fails with probability ~0.1 % per
// parameter; RANGENAV_MC_TRIALS=100 runs 100 trials, prints the table and applies the 0.7-1.4
// ratio bound.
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

int trialCount() {
  const char* env = std::getenv("RANGENAV_MC_TRIALS");
  if (!env) return 8;
  const int n = std::atoi(env);
  return n >= 3 ? n : 8;
}

/// Quantile of the chi-square distribution with k dof at standard-normal quantile z
/// (Wilson-Hilferty approximation).
double chi2Quantile(double k, double z) {
  const double c = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - c + z * std::sqrt(c), 3.0);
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
    for (const RefinedParameter& p : r.parameters)
      if (p.estimated) add("refined " + p.name, p.value - getParam(truth, p.which), p.sigma);
  }

  const double z = 3.29;  // two-sided 99.9 %
  const double k = trials - 1.0;
  const double lo = std::sqrt(chi2Quantile(k, -z) / k), hi = std::sqrt(chi2Quantile(k, z) / k);
  // With many trials the 99.9 % interval is narrower than the required 0.7-1.4: apply the latter.
  const double ratio_lo = trials >= 50 ? 0.7 : lo, ratio_hi = trials >= 50 ? 1.4 : hi;
  if (long_mode) {
    std::printf("Monte Carlo, %d trials; ratio = observed SD / RMS predicted sigma, allowed [%.2f, %.2f]\n", trials,
                ratio_lo, ratio_hi);
    std::printf("%-15s %6s %12s %12s %12s %7s %7s\n", "parameter", "unit", "bias", "obs SD", "pred sigma", "ratio",
                "bias/se");
  }
  for (const std::string& key : order) {
    const Stat& s = stats.at(key);
    const double n = static_cast<double>(s.err.size());
    if (n < trials) continue;  // estimated in only some trials: no statistic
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
  EXPECT_GE(order.size(), 12u);  // six closed-form + at least the six refined paper parameters
}
