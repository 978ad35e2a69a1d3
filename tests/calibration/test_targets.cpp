// Sub-pixel target refinement: exact answers on analytic Gaussian blobs, the predicted sigma
// against the observed spread, accuracy on the simulated target board against the simulator's
// truth (method x intensity noise), every error case, the CSV files and the CLI verb.
// RANGENAV_TARGETS_LONG=1 runs the board measurement with 8x8 intensity supersampling and 20 noise
// realisations per level (the table in docs/targets.md); CTest runs 4x4 and 3 realisations.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>

#include "calibration/Manifest.hpp"
#include "calibration/TargetRefinement.hpp"
#include "camera/ModelConfig.hpp"
#include "core/Error.hpp"
#include "core/Geometry.hpp"
#include "sim/Scene.hpp"
#include "sim/Simulator.hpp"

#include "tests/support/CliTest.hpp"

using namespace rangenav;

namespace {

/// Background B plus a point-sampled anisotropic Gaussian of amplitude A at (r0, c0).
IntensityImage gaussianBlob(int rows, int cols, double r0, double c0, double sr, double sc, double A, double B) {
  IntensityImage im;
  im.rows = rows;
  im.cols = cols;
  im.value.resize(static_cast<std::size_t>(rows * cols));
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      im.value[static_cast<std::size_t>(r * cols + c)] =
          B + A * std::exp(-0.5 * ((r - r0) * (r - r0) / (sr * sr) + (c - c0) * (c - c0) / (sc * sc)));
  return im;
}

void addNoise(IntensityImage& im, double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, sigma);
  for (double& v : im.value) v += g(rng);
}

template <class F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

// ---------------------------------------------------------------------------------------------
// Analytic blobs.

TEST(TargetRefinement, BothMethodsFindTheExactCentreOfASampledGaussian) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (int k = 0; k < 10; ++k) {
    const double r0 = 40 + u(rng), c0 = 50 + u(rng);
    const double sr = 1.4 + 0.09 * k, sc = 1.3;
    const IntensityImage im = gaussianBlob(80, 100, r0, c0, sr, sc, 180.0, 40.0);
    for (TargetMethod m : {TargetMethod::Centroid, TargetMethod::Gaussian}) {
      TargetRefineOptions o;
      o.method = m;
      o.noise_floor = 0.0;  // noise-free: no threshold, so the weights are the whole Gaussian ...
      o.window_px = 31;     // ... down to exp(-15^2 / (2 * 2.21^2)) ~ 1e-10 at the window border
      // Start 2 px off in both axes: the window must move onto the blob.
      const RefinedTarget t = refineTarget(im, r0 + 1.7, c0 - 1.9, o, "blob");
      // A sampled Gaussian's discrete centroid equals its centre up to exp(-2 pi^2 sigma^2).
      EXPECT_NEAR(t.row, r0, 1e-6) << toString(m) << " blob " << k;
      EXPECT_NEAR(t.col, c0, 1e-6) << toString(m) << " blob " << k;
      EXPECT_NEAR(t.background, 40.0, 1e-6);
      if (m == TargetMethod::Gaussian) {
        EXPECT_NEAR(t.peak, 180.0, 1e-6);
        EXPECT_NEAR(t.width_row_px, sr, 1e-6);
        EXPECT_NEAR(t.width_col_px, sc, 1e-6);
        EXPECT_LT(t.residual_rms, 1e-6);
      } else {
        EXPECT_NEAR(t.width_row_px, sr, 1e-4);  // second moment of a sampled Gaussian = sigma^2 (+ tiny)
        EXPECT_NEAR(t.width_col_px, sc, 1e-4);
      }
      EXPECT_GE(t.iterations, 2);  // moved at least once
    }
  }
}

TEST(TargetRefinement, PredictedSigmaMatchesTheObservedSpread) {
  // 200 noise realisations of one blob: the spread of the centres must match the sigma predicted
  // from the covariance (Gaussian) or from error propagation (centroid) within 0.75-1.33.
  const double r0 = 30.3, c0 = 29.8;
  const IntensityImage clean = gaussianBlob(60, 60, r0, c0, 2.2, 1.6, 120.0, 50.0);
  for (TargetMethod m : {TargetMethod::Centroid, TargetMethod::Gaussian}) {
    TargetRefineOptions o;
    o.method = m;
    double s2r = 0, s2c = 0, pr = 0, pc = 0, br = 0, bc = 0;
    const int n = 200;
    for (int k = 0; k < n; ++k) {
      IntensityImage im = clean;
      addNoise(im, 4.0, 100u + static_cast<unsigned>(k));
      const RefinedTarget t = refineTarget(im, 30, 30, o, "blob");
      s2r += (t.row - r0) * (t.row - r0);
      s2c += (t.col - c0) * (t.col - c0);
      br += t.row - r0;
      bc += t.col - c0;
      pr += t.row_sigma_px * t.row_sigma_px;
      pc += t.col_sigma_px * t.col_sigma_px;
    }
    const double obs_r = std::sqrt(s2r / n), obs_c = std::sqrt(s2c / n);
    const double pred_r = std::sqrt(pr / n), pred_c = std::sqrt(pc / n);
    std::printf("  %-8s observed RMS (row, col) = (%.4f, %.4f) px, predicted (%.4f, %.4f) px, bias (%.4f, %.4f)\n",
                toString(m).c_str(), obs_r, obs_c, pred_r, pred_c, br / n, bc / n);
    EXPECT_GT(obs_r / pred_r, 0.75) << toString(m);
    EXPECT_LT(obs_r / pred_r, 1.33) << toString(m);
    EXPECT_GT(obs_c / pred_c, 0.75) << toString(m);
    EXPECT_LT(obs_c / pred_c, 1.33) << toString(m);
    // Unbiased: the mean error within 4 standard errors of the mean.
    EXPECT_LT(std::fabs(br / n), 4 * pred_r / std::sqrt(n)) << toString(m);
    EXPECT_LT(std::fabs(bc / n), 4 * pred_c / std::sqrt(n)) << toString(m);
  }
}

// ---------------------------------------------------------------------------------------------
// The simulated target board.

bool longMode() { return std::getenv("RANGENAV_TARGETS_LONG") != nullptr; }

struct BoardDisc {
  std::string id;
  double row = 0, col = 0;            // truth: fromPoint(disc centre) [px]
  double rim_row = 0, rim_col = 0;    // area centroid of the projected rim [px]
};

struct Board {
  IntensityImage image;
  std::vector<BoardDisc> discs;
  double max_perspective_px = 0;      // largest |rim centroid - projected centre| [px]
};

/// The built-in target board through the paper's profile, intensity supersampled k x k.
const Board& board() {
  static const Board b = [] {
    Board out;
    const ScannerModel model(loadModel("perceptron5000-paper"));
    const Scene scene = loadScene("target-board");
    SimOptions so;
    so.intensity_supersample = longMode() ? 8 : 4;
    so.noise_m = 0.002;
    const SimResult r = simulate(scene, model, so);
    out.image.rows = r.image.rows;
    out.image.cols = r.image.cols;
    out.image.value = r.image.intensity;
    for (const SceneObject& ob : scene.objects) {
      if (ob.type != ShapeType::Disc) continue;
      const Eigen::Vector3d p = ob.T_world_object.translation();
      const Eigen::Vector3d u = ob.T_world_object.linear().col(0), v = ob.T_world_object.linear().col(1);
      BoardDisc d;
      d.id = "t" + std::to_string(ob.id);
      const PixelCoordinate pc = model.fromPoint(p);
      d.row = pc.row;
      d.col = pc.col;
      // Area centroid of the projected rim polygon (shoelace), an independent estimate of where
      // the image of the disc is centred.
      const int n = 720;
      std::vector<double> rr(n), cc(n);
      for (int k = 0; k < n; ++k) {
        const double phi = 2 * kPi * k / n;
        const PixelCoordinate q = model.fromPoint(p + ob.radius_m * (std::cos(phi) * u + std::sin(phi) * v));
        rr[static_cast<std::size_t>(k)] = q.row;
        cc[static_cast<std::size_t>(k)] = q.col;
      }
      double A = 0, sr = 0, sc = 0;
      for (int k = 0; k < n; ++k) {
        const std::size_t i = static_cast<std::size_t>(k), j = static_cast<std::size_t>((k + 1) % n);
        const double cross = rr[i] * cc[j] - rr[j] * cc[i];
        A += cross;
        sr += (rr[i] + rr[j]) * cross;
        sc += (cc[i] + cc[j]) * cross;
      }
      d.rim_row = sr / (3 * A);
      d.rim_col = sc / (3 * A);
      out.max_perspective_px = std::max(out.max_perspective_px, std::hypot(d.rim_row - d.row, d.rim_col - d.col));
      out.discs.push_back(d);
    }
    return out;
  }();
  return b;
}

struct Score {
  double rms = 0, max = 0, rms_rim = 0, mean_sigma = 0;
  int n = 0;
};

/// Refines every disc of the board at intensity noise `noise` over `reps` seeded realisations,
/// starting from the truth moved by up to +-2 px (uniform) and rounded to a pixel.
Score scoreBoard(TargetMethod m, double noise, int reps) {
  const Board& b = board();
  TargetRefineOptions o;
  o.method = m;
  Score s;
  double ss = 0, ss_rim = 0, sig = 0;
  for (int rep = 0; rep < reps; ++rep) {
    IntensityImage im = b.image;
    if (noise > 0) addNoise(im, noise, 1000u * static_cast<unsigned>(noise * 10) + static_cast<unsigned>(rep));
    std::mt19937 rng(50u + static_cast<unsigned>(rep));
    std::uniform_real_distribution<double> u(-2.0, 2.0);
    for (const BoardDisc& d : b.discs) {
      const double ar = std::round(d.row + u(rng)), ac = std::round(d.col + u(rng));
      const RefinedTarget t = refineTarget(im, ar, ac, o, d.id);
      const double e2 = (t.row - d.row) * (t.row - d.row) + (t.col - d.col) * (t.col - d.col);
      ss += e2;
      ss_rim += (t.row - d.rim_row) * (t.row - d.rim_row) + (t.col - d.rim_col) * (t.col - d.rim_col);
      s.max = std::max(s.max, std::sqrt(e2));
      if (longMode() && noise == 0.0)
        std::printf("    %-8s %s truth (%.3f, %.3f) error (%+.4f, %+.4f) px\n", toString(m).c_str(), d.id.c_str(), d.row,
                    d.col, t.row - d.row, t.col - d.col);
      sig += t.sigma_px * t.sigma_px;
      ++s.n;
    }
  }
  // RMS per axis (comparable with the per-axis sigma), as the FOV fit sees it.
  s.rms = std::sqrt(ss / (2.0 * s.n));
  s.rms_rim = std::sqrt(ss_rim / (2.0 * s.n));
  s.mean_sigma = std::sqrt(sig / s.n);
  return s;
}

TEST(TargetBoard, RefinedCentresMeetTheTenthOfAPixelTarget) {
  const Board& b = board();
  ASSERT_EQ(b.discs.size(), 35u);
  // The image of a disc is centred within a few thousandths of a pixel of its projected centre
  // (perspective and the mirror model's nonlinearity): far below what is measured here.
  std::printf("  largest offset between the projected centre and the projected rim's area centroid: %.4f px\n",
              b.max_perspective_px);
  EXPECT_LT(b.max_perspective_px, 0.02);
  const int reps = longMode() ? 20 : 3;
  std::printf("  %-9s %8s %12s %12s %14s %14s\n", "method", "noise", "RMS/axis px", "max px", "RMS vs rim px",
              "pred sigma px");
  std::map<std::pair<int, double>, Score> table;
  for (double noise : {0.0, 1.0, 2.0, 5.0})
    for (TargetMethod m : {TargetMethod::Centroid, TargetMethod::Gaussian}) {
      const Score s = scoreBoard(m, noise, noise == 0.0 ? 1 : reps);
      table[{static_cast<int>(m), noise}] = s;
      std::printf("  %-9s %8.1f %12.4f %12.4f %14.4f %14.4f\n", toString(m).c_str(), noise, s.rms, s.max, s.rms_rim,
                  s.mean_sigma);
    }
  // The target: 0.1 px per axis at the simulator's level (integer intensities, no added noise)
  // and with 2 units of intensity noise (contrast ~190), for the default (better) method.
  const int best = static_cast<int>(TargetRefineOptions{}.method);
  EXPECT_LT((table[{best, 0.0}].rms), 0.1);
  EXPECT_LT((table[{best, 2.0}].rms), 0.1);
  EXPECT_LE((table[{best, 2.0}].rms), (table[{static_cast<int>(TargetMethod::Centroid), 2.0}].rms) * 1.05);
}

// ---------------------------------------------------------------------------------------------
// Errors.

TEST(TargetRefinement, ErrorsNameTheTargetAndTheProblem) {
  const TargetRefineOptions o;
  const IntensityImage one = gaussianBlob(60, 60, 30, 30, 2.0, 1.5, 150, 40);
  // Outside the image.
  EXPECT_NE(errorOf([&] { refineTarget(one, 70, 30, o, "a.csv:3: target 't1'"); }).find("a.csv:3: target 't1': approximate position (row 70, col 30) is outside the 60x60 image"),
            std::string::npos);
  EXPECT_THROW(refineTarget(one, 70, 30, o, "x"), InputError);
  // Too close to the border.
  const IntensityImage edge = gaussianBlob(60, 60, 4, 30, 1.5, 1.5, 150, 40);
  EXPECT_NE(errorOf([&] { refineTarget(edge, 4, 30, o, "t"); }).find("too close to the image border"), std::string::npos);
  EXPECT_THROW(refineTarget(edge, 4, 30, o, "t"), DegenerateError);
  // The window walks outside: the blob is at row 8.6, the approximate position at row 18.
  const IntensityImage near = gaussianBlob(60, 60, 8.6, 30, 1.5, 1.5, 150, 40);
  TargetRefineOptions w21 = o;
  EXPECT_NE(errorOf([&] { refineTarget(near, 18, 30, w21, "t"); }).find("the window walked outside the image"),
            std::string::npos);
  // No peak.
  IntensityImage flat = gaussianBlob(60, 60, 30, 30, 2.0, 2.0, 0.0, 40);
  addNoise(flat, 2.0, 3);
  EXPECT_NE(errorOf([&] { refineTarget(flat, 30, 30, o, "t"); }).find("no peak above the background"), std::string::npos);
  // Two peaks in one window.
  IntensityImage two = gaussianBlob(60, 60, 30, 25, 1.5, 1.5, 150, 40);
  const IntensityImage other = gaussianBlob(60, 60, 30, 33, 1.5, 1.5, 150, 0);
  for (std::size_t i = 0; i < two.value.size(); ++i) two.value[i] += other.value[i];
  EXPECT_NE(errorOf([&] { refineTarget(two, 30, 29, o, "t"); }).find("two peaks"), std::string::npos);
  // ... which a smaller window separates.
  TargetRefineOptions small = o;
  small.window_px = 7;
  EXPECT_NEAR(refineTarget(two, 30, 25, small, "t").col, 25.0, 0.05);
  // Saturated: a blob clipped at 255.
  IntensityImage sat = gaussianBlob(60, 60, 30, 30, 2.5, 2.5, 600, 40);
  for (double& v : sat.value) v = std::min(v, 255.0);
  EXPECT_NE(errorOf([&] { refineTarget(sat, 30, 30, o, "t"); }).find("saturated target"), std::string::npos);
  TargetRefineOptions no_sat = o;
  no_sat.saturation_level = std::numeric_limits<double>::infinity();
  EXPECT_NO_THROW(refineTarget(sat, 30, 30, no_sat, "t"));  // a flat top is still symmetric
  // A blob longer than the window.
  const IntensityImage wide = gaussianBlob(60, 60, 30, 30, 1.5, 6.0, 150, 40);
  small.window_px = 9;
  EXPECT_NE(errorOf([&] { refineTarget(wide, 30, 30, small, "t"); }).find("does not fit the 9 px window"),
            std::string::npos);
  // Found too far from the approximate position (diagonally 8 + 8 px away).
  const IntensityImage far = gaussianBlob(60, 60, 38, 38, 1.5, 1.5, 150, 40);
  EXPECT_NE(errorOf([&] { refineTarget(far, 30, 30, o, "t"); }).find("from the approximate position"), std::string::npos);
  // Bad options.
  TargetRefineOptions bad = o;
  bad.window_px = 8;
  EXPECT_THROW(refineTarget(one, 30, 30, bad, "t"), ConfigError);
  bad.window_px = 3;
  EXPECT_THROW(validate(bad), ConfigError);
  EXPECT_EQ(targetMethodFromString("centroid", "m"), TargetMethod::Centroid);
  EXPECT_EQ(targetMethodFromString("gaussian", "m"), TargetMethod::Gaussian);
  EXPECT_NE(errorOf([] { targetMethodFromString("ellipse", "--method"); }).find("--method: unknown target method 'ellipse'"),
            std::string::npos);
  // An image whose buffer does not match its size.
  IntensityImage broken = one;
  broken.value.pop_back();
  EXPECT_THROW(refineTarget(broken, 30, 30, o, "t"), InputError);
}

// ---------------------------------------------------------------------------------------------
// CSV files.

TEST(TargetRefinement, TargetsTheImageCannotLocateAreLeftOutWithTheirReason) {
  // Four blobs in a 60 x 80 image: three fit a 21 px window, one sits 4 px from the top.
  IntensityImage im = gaussianBlob(60, 80, 30, 20, 1.5, 1.5, 150, 40);
  for (const auto& rc : {std::pair<double, double>{30, 55}, {15, 40}, {4, 65}})
    for (int r = 0; r < im.rows; ++r)
      for (int c = 0; c < im.cols; ++c)
        im.value[static_cast<std::size_t>(r * im.cols + c)] +=
            150 * std::exp(-0.5 * ((r - rc.first) * (r - rc.first) + (c - rc.second) * (c - rc.second)) / 2.25);
  const auto approx = parseApproxCsv("id,row,col\nt1,30,20\nt2,30,55\nt3,15,40\nt4,4,65\n", "a.csv");
  const TargetRefineOptions o;
  EXPECT_TRUE(targetWindowFits(30, 20, 60, 80, o));
  EXPECT_TRUE(targetWindowFits(10, 10, 60, 80, o));    // exactly 10 px on every side
  EXPECT_FALSE(targetWindowFits(9.4, 40, 60, 80, o));  // nearest pixel row 9
  EXPECT_FALSE(targetWindowFits(30, 69.6, 60, 80, o)); // nearest column 70: 9 px to the right border
  const TargetRefinementResult r = refineTargets(im, approx, o, "a.csv");
  ASSERT_EQ(r.refined.size(), 3u);
  EXPECT_EQ(r.refined[2].id, "t3");
  EXPECT_NEAR(r.refined[1].col, 55.0, 0.05);
  ASSERT_EQ(r.skipped.size(), 1u);
  EXPECT_EQ(r.skipped[0].id, "t4");
  EXPECT_EQ(r.skipped[0].line, 5);
  EXPECT_EQ(r.skipped[0].row, 4.0);
  EXPECT_EQ(r.skipped[0].reason.rfind("a.csv:5: target 't4': target too close to the image border", 0), 0u)
      << r.skipped[0].reason;
  // Listed in the CSV as comments (which every reader skips) and in the JSON report.
  const std::string note = skippedTargetsCsvComment(r.skipped);
  EXPECT_EQ(note.rfind("# left out: t4 (row 4, col 65): a.csv:5: target 't4': target too close", 0), 0u) << note;
  EXPECT_EQ(std::count(note.begin(), note.end(), '\n'), 1);
  const auto back = parseApproxCsv("id,row,col\nt1,1,2\n" + note, "b.csv");
  EXPECT_EQ(back.size(), 1u);
  const nlohmann::json j = nlohmann::json::parse(targetRefinementJson(r, o));
  EXPECT_EQ(j["refined"].size(), 3u);
  ASSERT_EQ(j["skipped"].size(), 1u);
  EXPECT_EQ(j["skipped"][0]["id"], "t4");
  EXPECT_EQ(j["skipped"][0]["line"], 5);
  EXPECT_EQ(j["window_px"], 21);
  // The survey may list the left-out target: the join takes the located ones.
  const auto survey = parseSurveyCsv("id,x_m,y_m,z_m\nt1,0,0,5\nt2,1,0,5\nt3,0,1,5\nt4,1,1,5\n", "s.csv");
  const std::vector<FovTarget> joined = joinWithSurvey(r.refined, approx, "a.csv", survey, "s.csv");
  ASSERT_EQ(joined.size(), 3u);
  EXPECT_EQ(joined[2].position_m, Eigen::Vector3d(0, 1, 5));
  // The step fails only when too few remain: with 4 needed, and the reason is named.
  const std::string e = errorOf([&] { refineTargets(im, approx, o, "a.csv", 4); });
  EXPECT_EQ(e.rfind("a.csv: 3 of 4 targets located, 4 needed; left out: a.csv:5: target 't4': target too close", 0), 0u)
      << e;
  EXPECT_THROW(refineTargets(im, approx, o, "a.csv", 4), DegenerateError);
  // A position outside the image is still a bad input, not a target to leave out.
  const auto outside = parseApproxCsv("id,row,col\nt1,30,20\nt9,75,20\n", "a.csv");
  EXPECT_THROW(refineTargets(im, outside, o, "a.csv", 1), InputError);
}

TEST(TargetCsv, ApproximatePositionsParseInAnyColumnOrder) {
  const auto a = parseApproxCsv("# approximate\ncol, id ,row\n\n10.5,t1,20\n 11 , t2 , 21.25\r\n", "a.csv");
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0].id, "t1");
  EXPECT_EQ(a[0].row, 20.0);
  EXPECT_EQ(a[0].col, 10.5);
  EXPECT_EQ(a[0].line, 4);
  EXPECT_EQ(a[1].id, "t2");
  EXPECT_EQ(a[1].row, 21.25);
  EXPECT_EQ(a[1].line, 5);
  const auto s = parseSurveyCsv("id,x_m,y_m,z_m\nt1,0.5,-0.25,4.0\n", "s.csv");
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].position_m, Eigen::Vector3d(0.5, -0.25, 4.0));
}

TEST(TargetCsv, ErrorsGiveFileLineAndColumn) {
  auto approxError = [](const std::string& text) { return errorOf([&] { parseApproxCsv(text, "a.csv"); }); };
  EXPECT_EQ(approxError("id,row,colx\n"), "a.csv:1:8: unknown column 'colx' (expected the header id,row,col)");
  EXPECT_EQ(approxError("id,row\n"), "a.csv:1:1: header lacks the column 'col' (expected id,row,col)");
  EXPECT_EQ(approxError("id,row,row\n"), "a.csv:1:8: column 'row' given twice");
  EXPECT_EQ(approxError("id,row,col\nt1,2,x3\n"), "a.csv:2:6: column 'col': expected a finite number, got 'x3'");
  EXPECT_EQ(approxError("id,row,col\nt1, nan ,3\n"), "a.csv:2:5: column 'row': expected a finite number, got 'nan'");
  EXPECT_EQ(approxError("id,row,col\nt1,2\n"), "a.csv:2:1: expected 3 comma-separated fields (id,row,col), got 2");
  EXPECT_EQ(approxError("id,row,col\nt1,2,3\n# c\nt1,4,5\n"), "a.csv:4:1: target id 't1' repeats line 2");
  EXPECT_EQ(approxError("id,row,col\n,2,3\n"), "a.csv:2:1: column 'id': empty target id");
  EXPECT_EQ(approxError("id,row,col\nt1,-2,3\n"), "a.csv:2:4: column 'row': expected a pixel row >= 0");
  EXPECT_EQ(approxError(""), "a.csv:1:1: empty file (expected the header id,row,col)");
  EXPECT_EQ(approxError("id,row,col\n"), "a.csv:1:1: no targets after the header");
  EXPECT_THROW(parseApproxCsv("id,row,col\nt1,2,x3\n", "a.csv"), FormatError);
  EXPECT_EQ(errorOf([] { parseSurveyCsv("id,x_m,y_m,z_m\nt1,1,2,-3\n", "s.csv"); }),
            "s.csv:2:8: target 't1' is behind the scanner (z_m = -3; expected z_m > 0, in front of it)");
  EXPECT_EQ(errorOf([] { parseSurveyCsv("id,x_m,y_m,z_m\nt1,1,1e999,3\n", "s.csv"); }),
            "s.csv:2:6: column 'y_m': expected a finite number, got '1e999'");
}

TEST(TargetCsv, SurveyJoinNeedsEveryIdInBothFiles) {
  const auto approx = parseApproxCsv("id,row,col\nt1,10,10\nt2,20,20\n", "a.csv");
  std::vector<RefinedTarget> refined(2);
  refined[0].id = "t1";
  refined[0].row = 10.25;
  refined[0].col = 9.5;
  refined[1].id = "t2";
  refined[1].row = 20.125;
  refined[1].col = 20;
  const auto survey = parseSurveyCsv("id,x_m,y_m,z_m\nt2,1,2,5\nt1,-1,0.5,4\n", "s.csv");
  const std::vector<FovTarget> j = joinWithSurvey(refined, approx, "a.csv", survey, "s.csv");
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[0].id, "t1");
  EXPECT_EQ(j[0].position_m, Eigen::Vector3d(-1, 0.5, 4));
  EXPECT_EQ(j[0].row, 10.25);
  EXPECT_EQ(j[0].col, 9.5);
  EXPECT_EQ(j[1].position_m, Eigen::Vector3d(1, 2, 5));
  // Round trip through the targets file `calibrate fov` reads.
  const TargetsCsv back = parseTargetsCsv(targetsCsvText(j, false), "T.csv");
  ASSERT_EQ(back.targets.size(), 2u);
  EXPECT_EQ(back.targets[1].row, 20.125);
  const auto short_survey = parseSurveyCsv("id,x_m,y_m,z_m\nt2,1,2,5\n", "s.csv");
  EXPECT_EQ(errorOf([&] { joinWithSurvey(refined, approx, "a.csv", short_survey, "s.csv"); }),
            "a.csv:2: target 't1' is not in the survey s.csv");
  const auto long_survey = parseSurveyCsv("id,x_m,y_m,z_m\nt2,1,2,5\nt1,1,1,4\nt3,0,0,3\n", "s.csv");
  EXPECT_EQ(errorOf([&] { joinWithSurvey(refined, approx, "a.csv", long_survey, "s.csv"); }),
            "s.csv:4: target 't3' has no approximate position in a.csv");
  // The refined-only file.
  refined[0].sigma_px = 0.01;
  refined[0].peak = 190;
  refined[0].background = 50;
  EXPECT_EQ(refinedTargetsCsvText({refined[0]}), "id,row,col,sigma_px,peak,background\nt1,10.25,9.5,0.01,190,50\n");
}

// ---------------------------------------------------------------------------------------------
// The CLI verb.

/// The verb under test.
const std::string kVerb = "calibrate targets";

using testsupport::CliRun;
using testsupport::exists;
using testsupport::slurp;
CliRun run(const std::string& args) { return testsupport::runCli(args); }

int lineCount(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

TEST(TargetsCli, RefinesTheSimulatedBoardFromEveryImageFormat) {
  const std::string d = ::testing::TempDir() + "rangenav_targets_cli_" + std::to_string(::getpid());
  ASSERT_EQ(std::system(("rm -rf '" + d + "' && mkdir -p '" + d + "'").c_str()), 0);
  const Board& b = board();
  std::ofstream approx(d + "/approx.csv"), survey(d + "/survey.csv");
  approx << "id,row,col\n";
  survey << "id,x_m,y_m,z_m\n";
  const Scene scene = loadScene("target-board");
  for (const SceneObject& ob : scene.objects) {
    if (ob.type != ShapeType::Disc) continue;
    const Eigen::Vector3d p = ob.T_world_object.translation();
    survey << "t" << ob.id << "," << p.x() << "," << p.y() << "," << p.z() << "\n";
  }
  for (const BoardDisc& disc : b.discs) approx << disc.id << "," << std::lround(disc.row + 1) << "," << std::lround(disc.col - 1) << "\n";
  approx.close();
  survey.close();
  for (const std::string ext : {"range", "pcd", "pgm"}) {
    const std::string img = d + "/board." + ext;
    const CliRun s = run("simulate --scene target-board --supersample 2 --noise-m 0.002 -o " + img);
    ASSERT_EQ(s.status, 0) << s.err;
    const CliRun t = run(kVerb + " --image " + img + " --approx " + d + "/approx.csv -o " + d + "/T_" + ext + ".csv");
    ASSERT_EQ(t.status, 0) << t.err;
    EXPECT_NE(t.out.find("calibrate targets: 35 of 35 targets located (centroid"), std::string::npos) << t.out;
    // id,row,col,sigma_px,peak,background: every centre within 0.1 px of the truth per axis.
    std::istringstream in(slurp(d + "/T_" + ext + ".csv"));
    std::string line;
    std::getline(in, line);
    EXPECT_EQ(line, "id,row,col,sigma_px,peak,background");
    int n = 0;
    while (std::getline(in, line)) {
      std::replace(line.begin(), line.end(), ',', ' ');
      std::istringstream f(line);
      std::string id;
      double row, col, sigma, peak, bg;
      ASSERT_TRUE(static_cast<bool>(f >> id >> row >> col >> sigma >> peak >> bg)) << line;
      EXPECT_NEAR(row, b.discs[static_cast<std::size_t>(n)].row, 0.1) << ext << " " << id;
      EXPECT_NEAR(col, b.discs[static_cast<std::size_t>(n)].col, 0.1) << ext << " " << id;
      EXPECT_GT(peak, 100);
      EXPECT_NEAR(bg, 255 * 0.2, 8);  // 0.2 x cos(incidence)
      ++n;
    }
    EXPECT_EQ(n, 35);
  }
  // With the survey: the targets file of `calibrate fov`, in the order of approx.csv.
  const CliRun j = run(kVerb + " --image " + d + "/board.range --approx " + d + "/approx.csv --survey " + d +
                       "/survey.csv --method gaussian -o " + d + "/T.csv");
  ASSERT_EQ(j.status, 0) << j.err;
  const TargetsCsv t = loadTargetsCsv(d + "/T.csv");
  ASSERT_EQ(t.targets.size(), 35u);
  EXPECT_EQ(t.targets[0].id, b.discs[0].id);
  EXPECT_NEAR(t.targets[0].row, b.discs[0].row, 0.1);
  EXPECT_NEAR(t.targets[0].position_m.z(), 4.999, 1e-9);
  // Errors: exit 2, one line naming the file, no output left behind.
  std::ofstream(d + "/short_survey.csv") << "id,x_m,y_m,z_m\nt101,0,0,5\n";
  const CliRun e1 = run(kVerb + " --image " + d + "/board.range --approx " + d + "/approx.csv --survey " + d +
                        "/short_survey.csv -o " + d + "/bad1.csv");
  EXPECT_EQ(e1.status, 2);
  EXPECT_EQ(lineCount(e1.err), 1) << e1.err;
  EXPECT_NE(e1.err.find("approx.csv:3: target 't102' is not in the survey"), std::string::npos) << e1.err;
  EXPECT_FALSE(exists(d + "/bad1.csv"));
  std::ofstream(d + "/edge.csv") << "id,row,col\nt1,3,200\n";
  const CliRun e2 = run(kVerb + " --image " + d + "/board.range --approx " + d + "/edge.csv -o " + d + "/bad2.csv");
  EXPECT_EQ(e2.status, 2);
  EXPECT_NE(e2.err.find("edge.csv:2: target 't1': target too close to the image border"), std::string::npos) << e2.err;
  EXPECT_FALSE(exists(d + "/bad2.csv"));
  const CliRun e3 = run(kVerb + " --image " + d + "/board.range --approx " + d + "/approx.csv --method ellipse -o " +
                        d + "/bad3.csv");
  EXPECT_EQ(e3.status, 2);
  EXPECT_NE(e3.err.find("--method: unknown target method 'ellipse'"), std::string::npos) << e3.err;
  EXPECT_FALSE(exists(d + "/bad3.csv"));
  std::remove((d + "/board.intensity.pgm").c_str());
  const CliRun e4 = run(kVerb + " --image " + d + "/board.pgm --approx " + d + "/approx.csv -o " + d + "/bad4.csv");
  EXPECT_EQ(e4.status, 2);
  EXPECT_NE(e4.err.find("board.pgm: a PGM range image has no intensity channel"), std::string::npos) << e4.err;
  std::system(("rm -rf '" + d + "'").c_str());
}

}  // namespace
