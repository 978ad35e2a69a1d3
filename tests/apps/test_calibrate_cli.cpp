// The calibration run through the built `rangenav` binary, as the README shows it: simulate a data
// set with a known true camera, calibrate range, fov, refine, write the quality report; check the
// recovered parameters against the truth and the report's figures. Then bad and degenerate data
// sets: exit status 2, one line naming the file (line, column) and the problem, no output left.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "calibration/Manifest.hpp"
#include "camera/ModelConfig.hpp"
#include "core/Geometry.hpp"

#include "tests/support/CliTest.hpp"

using namespace rangenav;
using nlohmann::json;

namespace {

using testsupport::CliRun;
using testsupport::exists;
using testsupport::slurp;
CliRun run(const std::string& args) { return testsupport::runCli(args); }
void spit(const std::string& path, const std::string& text) { testsupport::writeText(path, text); }
int lines(const std::string& s) { return testsupport::lineCount(s); }

void expectOneLineError(const CliRun& r, std::initializer_list<const char*> parts) {
  EXPECT_EQ(r.status, 2) << r.out << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  for (const char* p : parts) EXPECT_NE(r.err.find(p), std::string::npos) << r.err << " / " << p;
}

std::string sourceDir() { return RANGENAV_SOURCE_DIR; }

/// One simulated data set and the whole calibration run on it, shared by the checks below (one
/// test, so that CTest runs the pipeline once).
std::string dir_;
CliRun simulate_, range_, fov_, refine_, report_;

void setUpRun() {
    dir_ = ::testing::TempDir() + "rangenav_calcli_" + std::to_string(::getpid());
    std::system(("rm -rf '" + dir_ + "'").c_str());
    const std::string d = dir_;
    simulate_ = run("simulate-calibration --truth " + sourceDir() + "/configs/calibration/truth-example.yaml -o " + d +
                    " --seed 11");
    range_ = run("calibrate range --manifest " + d + "/range.yaml -o " + d + "/range-model.yaml --report " + d + "/range.json");
    fov_ = run("calibrate fov --model " + d + "/range-model.yaml --targets " + d + "/targets/targets.csv -o " + d +
               "/fov-model.yaml --report " + d + "/fov.json");
    refine_ = run("calibrate refine --manifest " + d + "/refine.yaml -o " + d + "/refined.yaml --report " + d + "/refine.json");
    report_ = run("report --model " + d + "/refined.yaml --validation " + d + "/validation.yaml -o " + d + "/report");
  }
void tearDownRun() { std::system(("rm -rf '" + dir_ + "'").c_str()); }

  /// Recovery targets of issue 3 at 2 mm range, 1 mm survey and 0.1 px target noise.
void expectRecovered(const ScannerParams& p, const ScannerParams& t, const std::string& what) {
    EXPECT_NEAR(p.standoff_units, t.standoff_units, 1.0) << what;
    EXPECT_NEAR(p.range_unit_m / t.range_unit_m - 1.0, 0.0, 5e-4) << what;
    EXPECT_NEAR(rad2deg(p.h_fov_rad), rad2deg(t.h_fov_rad), 0.05) << what;
    EXPECT_NEAR(rad2deg(p.v_fov_rad), rad2deg(t.v_fov_rad), 0.05) << what;
    EXPECT_NEAR(rad2deg(p.h_offset_rad), rad2deg(t.h_offset_rad), 0.02) << what;
    EXPECT_NEAR(rad2deg(p.v_offset_rad), rad2deg(t.v_offset_rad), 0.02) << what;
}

}  // namespace

static void checkEveryStepSucceeds() {
  EXPECT_EQ(simulate_.status, 0) << simulate_.err;
  EXPECT_EQ(range_.status, 0) << range_.err;
  EXPECT_EQ(fov_.status, 0) << fov_.err;
  EXPECT_EQ(refine_.status, 0) << refine_.err;
  EXPECT_EQ(report_.status, 0) << report_.err;
  EXPECT_NE(range_.out.find("rounds"), std::string::npos) << range_.out;
  EXPECT_NE(refine_.out.find("correlation"), std::string::npos) << refine_.out;
  EXPECT_NE(refine_.out.find("held fixed"), std::string::npos) << refine_.out;
}

static void checkTheDataSetIsComplete() {
  const CalibrationManifest m = loadCalibrationManifest(dir_ + "/range.yaml");
  EXPECT_EQ(m.model, "perceptron5000-paper");
  std::set<double> distances;
  for (const ManifestImage& im : m.images) {
    distances.insert(im.z_m);
    EXPECT_TRUE(exists(im.file)) << im.file;
  }
  EXPECT_GE(distances.size(), 12u);
  EXPECT_EQ(m.images.size(), 4 * distances.size());
  const ScannerParams truth = loadModelFile(sourceDir() + "/configs/calibration/truth-example.yaml");
  EXPECT_LT(*distances.begin(), truth.standoffDistance() + 0.5);                 // from the standoff ...
  EXPECT_GT(*distances.rbegin(), truth.maxPathLength() - 1.0);                  // ... to near the ambiguity interval
  const TargetsCsv t = loadTargetsCsv(dir_ + "/targets/targets.csv");
  EXPECT_GE(t.targets.size(), 30u);
  EXPECT_TRUE(t.has_ranges);
  // APPROX.csv: integer positions within 1 px of the measured ones (which are within 0.1 px noise of the truth).
  std::istringstream approx(slurp(dir_ + "/targets/approx.csv"));
  std::string line;
  std::getline(approx, line);
  EXPECT_EQ(line, "id,row,col");
  std::size_t n = 0;
  while (std::getline(approx, line)) {
    const auto c1 = line.find(','), c2 = line.rfind(',');
    const std::string id = line.substr(0, c1);
    const double row = std::stod(line.substr(c1 + 1, c2 - c1 - 1)), col = std::stod(line.substr(c2 + 1));
    EXPECT_EQ(row, std::floor(row));
    for (const FovTarget& ft : t.targets)
      if (ft.id == id) {
        EXPECT_LT(std::fabs(ft.row - row), 1.0) << id;
        EXPECT_LT(std::fabs(ft.col - col), 1.0) << id;
        ++n;
      }
  }
  EXPECT_EQ(n, t.targets.size());
  EXPECT_EQ(slurp(dir_ + "/targets/survey.csv").rfind("id,x_m,y_m,z_m\n", 0), 0u);
  EXPECT_TRUE(exists(dir_ + "/targets/board.range"));
  const ValidationManifest v = loadValidationManifest(dir_ + "/validation.yaml");
  EXPECT_EQ(v.images.size(), 2u);
  for (const ValidationImage& vi : v.images) {
    EXPECT_GE(vi.planes.size(), 5u) << vi.file;
    EXPECT_GE(vi.angles.size(), 10u) << vi.file;
  }
}

static void checkLmedsRejectsThePlantedOutlierDistance() {
  ASSERT_EQ(range_.status, 0) << range_.err;
  const json r = json::parse(slurp(dir_ + "/range.json"));
  const json& table = r["fit"]["table"];
  const std::size_t nd = table.size();
  // The misread tape (every image at index nd/3, 8 cm = ~39 units off) is rejected; the bumped
  // image (index 2nd/3) and the tilted one (index 1) are outvoted by the median of the medians,
  // so their distances stay inliers. The 1 mm tape noise (~0.5 unit) plus whole-unit medians can
  // push a good distance just past the 2.5-scale rule; such a marginal rejection stays below 1.5 units.
  EXPECT_FALSE(table[nd / 3]["inlier"].get<bool>());
  EXPECT_GT(std::fabs(table[nd / 3]["residual_units"].get<double>()), 30.0);
  EXPECT_TRUE(table[(2 * nd) / 3]["inlier"].get<bool>());
  EXPECT_TRUE(table[1]["inlier"].get<bool>());
  EXPECT_GT(table[(2 * nd) / 3]["spread_units"].get<double>(), 50.0);  // the bumped image is there
  std::size_t outliers = 0;
  for (std::size_t i = 0; i < nd; ++i)
    if (!table[i]["inlier"].get<bool>() && i != nd / 3) {
      ++outliers;
      EXPECT_LT(std::fabs(table[i]["residual_units"].get<double>()), 1.5) << "distance " << i;
    }
  EXPECT_LE(outliers, 2u);
  EXPECT_TRUE(r["alternation"]["converged"].get<bool>());
  EXPECT_GE(r["alternation"]["rounds"].size(), 2u);
}

static void checkRecoversTheTrueCameraWithinTheTargets() {
  ASSERT_EQ(refine_.status, 0) << refine_.err;
  const ScannerParams truth = loadModelFile(sourceDir() + "/configs/calibration/truth-example.yaml");
  expectRecovered(loadModelFile(dir_ + "/fov-model.yaml"), truth, "closed form (range + fov)");
  expectRecovered(loadModelFile(dir_ + "/refined.yaml"), truth, "joint refinement");
  const json j = json::parse(slurp(dir_ + "/refine.json"));
  EXPECT_TRUE(j["converged"].get<bool>());
  for (const char* p : {"H", "V", "H0", "V0", "r0", "delta"}) EXPECT_TRUE(j["parameters"][p]["sigma"].is_number()) << p;
  EXPECT_EQ(j["correlation"]["matrix"].size(), j["correlation"]["names"].size());
}

static void checkReportHasTheFiguresAndTheOrthogonalModelWarpsPlanes() {
  ASSERT_EQ(report_.status, 0) << report_.err;
  // VTK's own warnings (e.g. vtkInteractorStyleSwitchBase from the charts) never reach the terminal.
  EXPECT_EQ(report_.err.find("vtk"), std::string::npos) << report_.err;
  EXPECT_EQ(report_.err.find("Warning"), std::string::npos) << report_.err;
  EXPECT_TRUE(exists(dir_ + "/report/report.html"));
  const json j = json::parse(slurp(dir_ + "/report/report.json"));
  for (const char* k : {"parameters", "planes", "angles", "range_fit", "targets", "changes", "verdicts"})
    ASSERT_TRUE(j.contains(k)) << k;
  for (const char* p : {"H", "V", "H0", "V0", "r0", "delta"}) {
    EXPECT_TRUE(j["parameters"][p]["value"].is_number()) << p;
    EXPECT_TRUE(j["parameters"][p]["sigma"].is_number()) << p;  // from the refine report of this very model
    EXPECT_TRUE(j["parameters"][p]["unit"].is_string()) << p;
  }
  ASSERT_GE(j["planes"].size(), 10u);
  double mirror = 0, ortho = 0;
  for (const json& p : j["planes"]) {
    mirror += p["rms_m"]["mirror"].get<double>();
    ortho += p["rms_m"]["orthogonal"].get<double>();
    EXPECT_LT(p["rms_m"]["mirror"].get<double>(), 0.004) << p["id"];
    EXPECT_GE(p["max_m"]["mirror"].get<double>(), p["rms_m"]["mirror"].get<double>());
  }
  EXPECT_GT(ortho, mirror) << "the orthogonal model's plane RMS is larger than the mirror model's";
  ASSERT_GE(j["angles"].size(), 10u);
  for (const json& a : j["angles"]) {
    EXPECT_TRUE(a["measured_deg"]["mirror"].is_number());
    EXPECT_LT(std::fabs(a["measured_deg"]["mirror"].get<double>() - a["known_deg"].get<double>()), 0.5) << a;
  }
  const json& t = j["targets"];
  ASSERT_GE(t.size(), 30u);
  for (std::size_t i = 1; i < t.size(); ++i) EXPECT_GE(t[i - 1]["residual_px"].get<double>(), t[i]["residual_px"].get<double>());
  for (const json& v : j["verdicts"]) {
    if (!v["informative"].get<bool>()) {
      EXPECT_TRUE(v["pass"].get<bool>()) << v;
    }
  }
  const std::string html = slurp(dir_ + "/report/report.html");
  EXPECT_NE(html.find("<table"), std::string::npos);
  EXPECT_NE(html.find("orthogonal"), std::string::npos);
  // PNG plots: range fit, residuals, targets, a residual map per image and model, histograms.
  ASSERT_GE(j["plots"].size(), 9u);
  for (const json& p : j["plots"]) {
    const std::string name = p.get<std::string>();
    EXPECT_GT(slurp(dir_ + "/report/" + name).size(), 1000u) << name;
    EXPECT_NE(html.find("\" alt=\"" + name + "\""), std::string::npos) << name;  // inlined
  }
}

TEST(CalibrationRun, SimulateCalibrateRefineReport) {
  setUpRun();
  {
    SCOPED_TRACE("every step succeeds");
    checkEveryStepSucceeds();
  }
  {
    SCOPED_TRACE("the data set is complete");
    checkTheDataSetIsComplete();
  }
  {
    SCOPED_TRACE("LMedS rejects the planted outlier distance");
    checkLmedsRejectsThePlantedOutlierDistance();
  }
  {
    SCOPED_TRACE("recovery targets");
    checkRecoversTheTrueCameraWithinTheTargets();
  }
  {
    SCOPED_TRACE("report");
    checkReportHasTheFiguresAndTheOrthogonalModelWarpsPlanes();
  }
  if (!::testing::Test::HasFailure()) tearDownRun();  // keep the data set for inspection when something failed
}

// ---------------------------------------------------------------------------------------------
// Bad and degenerate data sets.

namespace {

class BadData : public ::testing::Test {
protected:
  std::string d;
  void SetUp() override {
    d = ::testing::TempDir() + "rangenav_calcli_bad_" + std::to_string(::getpid()) + "_" +
        ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::system(("rm -rf '" + d + "' && mkdir -p '" + d + "'").c_str());
  }
  void TearDown() override { std::system(("rm -rf '" + d + "'").c_str()); }

  /// A flat plane image of the paper profile at z [m].
  std::string plane(double z) {
    const std::string f = d + "/plane_" + std::to_string(z) + ".pcd";
    if (!exists(f)) {
      EXPECT_EQ(run("simulate --scene flat-target:" + std::to_string(z) + " -o " + f).status, 0);
    }
    return f;
  }
  void expectNoOutput() {
    EXPECT_FALSE(exists(d + "/out.yaml"));
    EXPECT_FALSE(exists(d + "/out.json"));
  }
  static std::string targetsCsv(const std::vector<std::array<double, 5>>& rows) {
    std::string s = "id,x_m,y_m,z_m,row,col\n";
    int i = 0;
    for (const auto& r : rows) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "t%d,%.6f,%.6f,%.6f,%.4f,%.4f\n", i++, r[0], r[1], r[2], r[3], r[4]);
      s += buf;
    }
    return s;
  }
  /// Targets at the given pixels, placed with the paper profile at 4 m.
  static std::string targetsAt(const std::vector<std::pair<double, double>>& px) {
    const ScannerModel m(profile("perceptron5000-paper"));
    std::vector<std::array<double, 5>> rows;
    for (const auto& p : px) {
      const Eigen::Vector3d x = m.toPoint(p.first, p.second, m.rangeUnits(4.0));
      rows.push_back({x.x(), x.y(), x.z(), p.first, p.second});
    }
    return targetsCsv(rows);
  }
};

}  // namespace

TEST_F(BadData, ManifestErrorsNameLineAndColumn) {
  spit(d + "/m.yaml", "model: perceptron5000-paper\nimages:\n  - {file: a.pcd, z: 1.5}\n");
  expectOneLineError(run("calibrate range --manifest " + d + "/m.yaml -o " + d + "/out.yaml"), {"m.yaml:3:19", "unknown key 'z'"});
  spit(d + "/m.yaml", "model: perceptron5000-paper\nimages:\n  - {file: missing.pcd, z_m: 1.5}\n");
  expectOneLineError(run("calibrate range --manifest " + d + "/m.yaml -o " + d + "/out.yaml"), {"m.yaml:3:5", "missing.pcd"});
  spit(d + "/m.yaml", "model: no-such-profile.yaml\nimages: []\n");
  expectOneLineError(run("calibrate range --manifest " + d + "/m.yaml -o " + d + "/out.yaml"), {"m.yaml:1:8", "model"});
  expectNoOutput();
}

TEST_F(BadData, AllPlanesAtOneDistanceOrTooFewDistances) {
  const std::string a = plane(2.0), b = plane(3.0);
  spit(d + "/m.yaml", "model: perceptron5000-paper\nimages:\n  - {file: " + a + ", z_m: 2.0}\n  - {file: " + a +
                          ", z_m: 2.0}\n  - {file: " + a + ", z_m: 2.0}\n");
  expectOneLineError(run("calibrate range --manifest " + d + "/m.yaml -o " + d + "/out.yaml --report " + d + "/out.json"),
                     {"m.yaml", "degenerate data", "one distance"});
  spit(d + "/m.yaml", "model: perceptron5000-paper\nimages:\n  - {file: " + a + ", z_m: 2.0}\n  - {file: " + b + ", z_m: 3.0}\n");
  expectOneLineError(run("calibrate range --manifest " + d + "/m.yaml -o " + d + "/out.yaml --report " + d + "/out.json"),
                     {"m.yaml", "degenerate data", "at least 3 distinct distances"});
  spit(d + "/m.yaml", "model: perceptron5000-paper\n");
  expectOneLineError(run("calibrate range --manifest " + d + "/m.yaml -o " + d + "/out.yaml"), {"m.yaml", "no plane images"});
  expectNoOutput();
}

TEST_F(BadData, ImagesOfTheWrongSize) {
  // A 4 x 4 USF image (10 header lines, an empty line, 16 big-endian words).
  std::string usf = "rows: 4\ncols: 4\n";
  for (int i = 0; i < 8; ++i) usf += "x\n";
  usf += "\n";
  for (int i = 0; i < 16; ++i) usf += std::string("\0\0\x03\xe8", 4);
  spit(d + "/small.range", usf);
  spit(d + "/m.yaml", "model: perceptron5000-paper\nimages:\n  - {file: small.range, z_m: 2.0}\n");
  expectOneLineError(run("calibrate range --manifest " + d + "/m.yaml -o " + d + "/out.yaml"),
                     {"m.yaml:3:5", "small.range", "image is 4x4", "512x512"});
  expectOneLineError(run("calibrate refine --manifest " + d + "/m.yaml -o " + d + "/out.yaml"), {"m.yaml:3:5", "image is 4x4"});
  expectNoOutput();
}

TEST_F(BadData, TooFewTargetsTargetsOnOneRowAndTargetsBehindTheScanner) {
  spit(d + "/two.csv", targetsAt({{100, 100}, {300, 400}}));
  expectOneLineError(run("calibrate fov --model perceptron5000-paper --targets " + d + "/two.csv -o " + d + "/out.yaml"),
                     {"two.csv", "degenerate data", "at least 3 calibration targets"});
  spit(d + "/row.csv", targetsAt({{200, 50}, {200, 150}, {200, 250}, {200, 350}, {200, 450}}));
  expectOneLineError(run("calibrate fov --model perceptron5000-paper --targets " + d + "/row.csv -o " + d + "/out.yaml"),
                     {"row.csv", "degenerate data", "row"});
  spit(d + "/behind.csv", targetsCsv({{0.1, 0.2, 3.0, 100, 100}, {0.3, 0.1, -2.0, 200, 300}}));
  expectOneLineError(run("calibrate fov --model perceptron5000-paper --targets " + d + "/behind.csv -o " + d + "/out.yaml"),
                     {"behind.csv:3:", "behind the scanner"});
  spit(d + "/bad.csv", "id,x_m,y_m,z_m,row,col\nt0,0.1,0.2,3.0,100\n");
  expectOneLineError(run("calibrate fov --model perceptron5000-paper --targets " + d + "/bad.csv -o " + d + "/out.yaml"),
                     {"bad.csv:2:", "expected 6 comma-separated fields"});
  expectNoOutput();
  // The three good ones work.
  spit(d + "/ok.csv", targetsAt({{60, 60}, {60, 450}, {250, 250}, {450, 70}, {440, 440}}));
  const CliRun ok = run("calibrate fov --model perceptron5000-paper --targets " + d + "/ok.csv -o " + d + "/out.yaml");
  EXPECT_EQ(ok.status, 0) << ok.err;
  const ScannerParams p = loadModelFile(d + "/out.yaml"), t = profile("perceptron5000-paper");
  // Exact but for the CSV's rounding (1 um, 1e-4 px).
  EXPECT_NEAR(rad2deg(p.h_fov_rad), rad2deg(t.h_fov_rad), 1e-4);
  EXPECT_NEAR(rad2deg(p.v_offset_rad), rad2deg(t.v_offset_rad), 1e-4);
}

TEST_F(BadData, SimulateCalibrationRefusesAnExistingDataSetAndBadOptions) {
  spit(d + "/range.yaml", "model: x\n");
  expectOneLineError(run("simulate-calibration --truth perceptron5000-paper -o " + d), {"already holds"});
  expectOneLineError(run("simulate-calibration --truth perceptron5000-paper -o " + d + "/new --distances 5"),
                     {"--distances"});
  EXPECT_FALSE(exists(d + "/new"));
  // A camera that sees too few targets fails after the plane images were simulated: nothing stays.
  spit(d + "/narrow.yaml", "profile: perceptron5000-paper\nh_fov_deg: 4\nv_fov_deg: 4\n");
  expectOneLineError(run("simulate-calibration --truth " + d + "/narrow.yaml -o " + d + "/narrow"),
                     {"narrow.yaml", "fewer than 6 targets"});
  EXPECT_FALSE(exists(d + "/narrow"));
}

// ---------------------------------------------------------------------------------------------
// A camera unlike both profiles (issue 11): 200 x 240 pixels, nod angle 44 deg, h2 5.8 cm,
// non-zero H0 and V0, every FOV and range parameter different, started from the paper's FOV and
// range values. Everything with default options, from simulate-calibration to report, as the
// README's chain runs it (calibrate fov reads the sub-pixel centres of calibrate targets).

namespace {

const char* kOddTruth =
    "model: mirror\nrows: 200\ncols: 240\nh_fov_deg: 55.2\nv_fov_deg: 39.4\nh_offset_deg: -2.9\nv_offset_deg: -0.55\n"
    "standoff_units: 642.5\nrange_unit_m: 0.0021130\nh1_m: 0.030\nh2_m: 0.058\nl_m: -0.055\nfacet_slope_deg: 45\n"
    "nod_angle_deg: 44\nangle_step: intervals\nrange_bits: 12\n";
// The paper's FOV and range values on the camera's known geometry and image size.
const char* kOddStart =
    "model: mirror\nrows: 200\ncols: 240\nh_fov_deg: 61.03\nv_fov_deg: 37.68\nh_offset_deg: -3.89\nv_offset_deg: -1.05\n"
    "standoff_units: 656.0\nrange_unit_m: 0.0020644\nh1_m: 0.030\nh2_m: 0.058\nl_m: -0.055\nfacet_slope_deg: 45\n"
    "nod_angle_deg: 44\nangle_step: intervals\nrange_bits: 12\n";

}  // namespace

TEST(CalibrationRun, ACameraUnlikeTheProfilesWithDefaultOptionsFromSimulationToReport) {
  const std::string d = testsupport::freshDir("rangenav_calcli_odd");
  spit(d + "/T.yaml", kOddTruth);
  spit(d + "/S.yaml", kOddStart);
  const std::string c = d + "/cal";
  const CliRun sim = run("simulate-calibration --truth " + d + "/T.yaml --start " + d + "/S.yaml -o " + c);
  ASSERT_EQ(sim.status, 0) << sim.err;
  // Targets whose 21 px window does not fit the 200 x 240 image are marked, not dropped.
  const std::string approx = slurp(c + "/targets/approx.csv");
  const std::size_t marked = static_cast<std::size_t>(std::count(approx.begin(), approx.end(), '#'));
  EXPECT_GE(marked, 1u) << approx;
  EXPECT_NE(sim.out.find("near the border"), std::string::npos) << sim.out;

  const CliRun tg = run("calibrate targets --image " + c + "/targets/board.range --approx " + c +
                        "/targets/approx.csv --survey " + c + "/targets/survey.csv -o " + c +
                        "/targets/refined.csv --report " + c + "/targets/targets.json");
  ASSERT_EQ(tg.status, 0) << tg.err;
  const json tj = json::parse(slurp(c + "/targets/targets.json"));
  EXPECT_EQ(tj["skipped"].size(), marked) << tg.out;  // exactly the marked ones are left out
  for (const json& k : tj["skipped"]) {
    EXPECT_NE(approx.find("near the border: " + k["id"].get<std::string>() + " "), std::string::npos) << k;
    EXPECT_NE(k["reason"].get<std::string>().find("too close to the image border"), std::string::npos) << k;
  }
  const TargetsCsv refined = loadTargetsCsv(c + "/targets/refined.csv");
  const TargetsCsv noisy = loadTargetsCsv(c + "/targets/targets.csv");
  EXPECT_EQ(refined.targets.size() + marked, noisy.targets.size());
  EXPECT_NE(slurp(c + "/targets/refined.csv").find("# left out: "), std::string::npos);

  const CliRun rg = run("calibrate range --manifest " + c + "/range.yaml -o " + c + "/range-model.yaml --report " + c +
                        "/range.json");
  ASSERT_EQ(rg.status, 0) << rg.err;
  const CliRun fv = run("calibrate fov --model " + c + "/range-model.yaml --targets " + c + "/targets/refined.csv -o " +
                        c + "/fov-model.yaml --report " + c + "/fov.json");
  ASSERT_EQ(fv.status, 0) << fv.err;
  const CliRun rf = run("calibrate refine --manifest " + c + "/refine.yaml -o " + c + "/refined.yaml --report " + c +
                        "/refine.json");
  ASSERT_EQ(rf.status, 0) << rf.err;
  const CliRun rp = run("report --model " + c + "/refined.yaml --validation " + c + "/validation.yaml --truth " + c +
                        "/truth.yaml -o " + c + "/report");
  ASSERT_EQ(rp.status, 0) << rp.err;

  // The calibrated camera is the true one.
  const ScannerParams truth = loadModelFile(c + "/truth.yaml");
  const ScannerParams fov = loadModelFile(c + "/fov-model.yaml");
  EXPECT_NEAR(rad2deg(fov.h_fov_rad), rad2deg(truth.h_fov_rad), 0.05);
  EXPECT_NEAR(rad2deg(fov.v_fov_rad), rad2deg(truth.v_fov_rad), 0.05);
  EXPECT_NEAR(rad2deg(fov.h_offset_rad), rad2deg(truth.h_offset_rad), 0.02);
  EXPECT_NEAR(rad2deg(fov.v_offset_rad), rad2deg(truth.v_offset_rad), 0.02);
  const ScannerParams p = loadModelFile(c + "/refined.yaml");
  EXPECT_EQ(p.rows, 200);
  EXPECT_EQ(p.cols, 240);
  EXPECT_NEAR(p.standoff_units, truth.standoff_units, 1.5);
  EXPECT_NEAR(p.range_unit_m / truth.range_unit_m - 1.0, 0.0, 1e-3);
  EXPECT_NEAR(rad2deg(p.h_fov_rad), rad2deg(truth.h_fov_rad), 0.05);
  EXPECT_NEAR(rad2deg(p.v_fov_rad), rad2deg(truth.v_fov_rad), 0.05);
  EXPECT_NEAR(rad2deg(p.h_offset_rad), rad2deg(truth.h_offset_rad), 0.02);
  EXPECT_NEAR(rad2deg(p.v_offset_rad), rad2deg(truth.v_offset_rad), 0.02);

  // The report: truth with errors in sigma, the left-out targets, provenance, groups, uncertainty.
  const json j = json::parse(slurp(c + "/report/report.json"));
  ASSERT_TRUE(j["truth"].is_object());
  for (const char* n : {"H", "V", "H0", "V0", "r0", "delta"}) {
    const json& t = j["truth"]["parameters"][n];
    EXPECT_DOUBLE_EQ(t["error"].get<double>(), t["value"].get<double>() - t["true"].get<double>()) << n;
    ASSERT_TRUE(t["error_in_sigma"].is_number()) << n;
    EXPECT_LT(std::fabs(t["error_in_sigma"].get<double>()), 5.0) << n;
  }
  EXPECT_DOUBLE_EQ(j["truth"]["parameters"]["V0"]["true"].get<double>(), -0.55);
  EXPECT_EQ(j["targets_left_out"].size(), marked);
  EXPECT_EQ(j["provenance"]["version"].get<std::string>().empty(), false);
  EXPECT_NE(j["provenance"]["command_line"].get<std::string>().find("report --model"), std::string::npos);
  bool has_truth_input = false;
  for (const json& f : j["provenance"]["inputs"]) {
    EXPECT_EQ(f["sha256"].get<std::string>().size(), 64u) << f;
    has_truth_input = has_truth_input || f["role"] == "true model";
  }
  EXPECT_TRUE(has_truth_input);
  std::set<std::string> groups;
  for (const json& g : j["refinement"]["groups"]) groups.insert(g["name"].get<std::string>());
  for (const char* g : {"target pixels", "target ranges", "plane points"}) EXPECT_TRUE(groups.count(g)) << g;
  ASSERT_TRUE(j["uncertainty"].is_object());
  EXPECT_EQ(j["uncertainty"]["source"], "refine");
  EXPECT_GT(j["uncertainty"]["median_mm"].get<double>(), 0.0);
  for (const json& v : j["verdicts"]) {
    if (!v["informative"].get<bool>()) {
      EXPECT_TRUE(v["pass"].get<bool>()) << v;
    }
  }
  const std::string html = slurp(c + "/report/report.html");
  for (const char* section : {"Provenance", "Targets left out", "Uncertainty map", "&chi;&sup2; / dof", "error [sigma]",
                              "data:image/png;base64,"})
    EXPECT_NE(html.find(section), std::string::npos) << section;
  std::system(("rm -rf '" + d + "'").c_str());
}
