// The synthetic calibration data set: the board jitter moves the target board across the view by
// a seeded offset (sub-pixel phases change from seed to seed), and without it nothing changes.
#include <gtest/gtest.h>

#include <map>
#include <string>

#include "calibration/CalibrationDataSet.hpp"
#include "calibration/TargetRefinement.hpp"
#include "camera/ModelConfig.hpp"
#include "core/Error.hpp"

using namespace rangenav;

namespace {

/// A small camera (fast to simulate) that sees the whole board.
ScannerParams smallCamera() {
  ScannerParams p = profile("perceptron5000-paper");
  p.profile.clear();
  p.rows = 200;
  p.cols = 240;
  return p;
}

struct Files {
  CalibrationDataSet ds;
  std::map<std::string, std::string> text;
};

Files simulate(std::uint64_t seed, double jitter_m) {
  CalibrationDataSetOptions o;
  o.seed = seed;
  o.board_jitter_m = jitter_m;
  o.distances = 12;
  Files f;
  f.ds = simulateCalibrationDataSet(smallCamera(), o, [](const std::string&, const RangeImage&) {});
  for (const DataSetFile& file : f.ds.files) f.text[file.path] = file.text;
  return f;
}

std::map<std::string, Eigen::Vector3d> surveyOf(const Files& f) {
  std::map<std::string, Eigen::Vector3d> out;
  for (const SurveyPoint& p : parseSurveyCsv(f.text.at("targets/survey.csv"), "survey.csv")) out[p.id] = p.position_m;
  return out;
}

}  // namespace

TEST(CalibrationDataSet, BoardJitterMovesTheBoardBySeededOffsets) {
  const Files fixed1 = simulate(1, 0.0), fixed2 = simulate(2, 0.0);
  // Without jitter the board stays put: the approximate pixel positions are the same for any seed.
  EXPECT_EQ(fixed1.text.at("targets/approx.csv"), fixed2.text.at("targets/approx.csv"));
  EXPECT_EQ(fixed1.ds.board_offset_m, Eigen::Vector2d::Zero());

  const Files j1 = simulate(1, 0.05), j1again = simulate(1, 0.05), j2 = simulate(2, 0.05);
  // Deterministic for a seed, different between seeds, inside the bound.
  EXPECT_EQ(j1.text.at("targets/survey.csv"), j1again.text.at("targets/survey.csv"));
  EXPECT_NE(j1.text.at("targets/approx.csv"), j2.text.at("targets/approx.csv"));
  for (const Files* f : {&j1, &j2}) {
    EXPECT_LE(f->ds.board_offset_m.cwiseAbs().maxCoeff(), 0.05);
    EXPECT_GT(f->ds.board_offset_m.norm(), 0.0);
  }
  // Every surveyed target moved by the reported offset (within the 1 mm survey noise of both).
  const auto s0 = surveyOf(fixed1), s1 = surveyOf(j1);
  int common = 0;
  for (const auto& [id, p] : s1) {
    if (!s0.count(id)) continue;
    ++common;
    const Eigen::Vector3d d = p - s0.at(id);
    EXPECT_NEAR(d.x(), j1.ds.board_offset_m.x(), 0.006) << id;
    EXPECT_NEAR(d.y(), j1.ds.board_offset_m.y(), 0.006) << id;
    EXPECT_NEAR(d.z(), 0.0, 0.006) << id;
  }
  EXPECT_GE(common, 6);
}

TEST(CalibrationDataSet, BoardJitterOutOfRangeIsRefusedNamingTheOption) {
  for (const double bad : {-0.01, 0.6}) {
    CalibrationDataSetOptions o;
    o.board_jitter_m = bad;
    try {
      validate(o);
      ADD_FAILURE() << "accepted " << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("--board-jitter-m"), std::string::npos) << e.what();
    }
  }
}
