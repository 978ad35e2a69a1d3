// Report figures: plane residuals under both models against an independent computation, angles,
// target residuals, verdict thresholds, the JSON keys and the HTML page.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <Eigen/SVD>
#include <cmath>
#include <random>

#include "calibration/Report.hpp"
#include "camera/ModelConfig.hpp"
#include "core/Error.hpp"
#include "test_fit_synthetic.hpp"

using namespace rangenav;
using nlohmann::json;

namespace {

ScannerParams truth() { return profile("perceptron5000-paper"); }

/// Exact (unquantized, noise-free) raw ranges of `plane` seen through `model`, in rows/cols
/// [r0, r1) x [c0, c1); the pixel indices of the valid ones.
RangeImage exactPlaneImage(const ScannerModel& model, const Plane& plane, int r0, int r1, int c0, int c1,
                           std::vector<std::size_t>& indices) {
  const ScannerParams& p = model.params();
  RangeImage img(p.rows, p.cols);
  std::fill(img.valid.begin(), img.valid.end(), 0);
  for (int r = r0; r < r1; ++r)
    for (int c = c0; c < c1; ++c) {
      const PixelRay ray = model.ray(r, c);
      const double t = (plane.d - plane.normal.dot(ray.origin)) / plane.normal.dot(ray.direction);
      const std::size_t i = img.index(r, c);
      img.range[i] = model.rangeUnits(t + ray.internal_path_m);
      img.valid[i] = 1;
      indices.push_back(i);
    }
  return img;
}

Plane planeThrough(const Eigen::Vector3d& normal, double d) {
  Plane pl;
  pl.normal = normal.normalized();
  pl.d = d;
  return pl;
}

/// RMS of the orthogonal-model points of the pixels, written out from paper-notes §1 (p = R d),
/// fitted with an SVD: independent of ScannerModel and Geometry.
double independentOrthogonalRms(const RangeImage& img, const std::vector<std::size_t>& idx, const ScannerParams& p) {
  Eigen::MatrixXd pts(static_cast<Eigen::Index>(idx.size()), 3);
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const double row = static_cast<double>(idx[k] / static_cast<std::size_t>(img.cols));
    const double col = static_cast<double>(idx[k] % static_cast<std::size_t>(img.cols));
    const double a = p.h_offset_rad + p.h_fov_rad * ((p.cols - 1) / 2.0 - col) / (p.cols - 1);
    const double b = p.v_offset_rad + p.v_fov_rad * ((p.rows - 1) / 2.0 - row) / (p.rows - 1);
    const double R = (img.range[idx[k]] + p.standoff_units) * p.range_unit_m;
    pts.row(static_cast<Eigen::Index>(k)) << R * std::sin(a), R * std::cos(a) * std::sin(b), R * std::cos(a) * std::cos(b);
  }
  const Eigen::RowVector3d mean = pts.colwise().mean();
  const Eigen::MatrixXd centred = pts.rowwise() - mean;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(centred, Eigen::ComputeThinV);
  const Eigen::Vector3d n = svd.matrixV().col(2);
  return std::sqrt((centred * n).squaredNorm() / static_cast<double>(idx.size()));
}

}  // namespace

TEST(ReportPlanes, MirrorModelIsExactAndTheOrthogonalModelWarpsThePlane) {
  const ScannerParams p = truth();
  ASSERT_EQ(p.angle_step, AngleStep::Intervals);
  const ScannerModel m(p);
  const Plane plane = planeThrough(Eigen::Vector3d(0.25, -0.1, 1.0), 2.2);
  std::vector<std::size_t> idx;
  const RangeImage img = exactPlaneImage(m, plane, 60, 460, 40, 480, idx);
  const PlaneCheck c = checkPlane(img, idx, p, "exact.range", "wall");
  EXPECT_EQ(c.points, idx.size());
  EXPECT_LT(c.rms_mirror_m, 1e-9);
  EXPECT_LT(c.max_mirror_m, 1e-8);
  EXPECT_NEAR(std::fabs(c.mirror_plane.normal.dot(plane.normal)), 1.0, 1e-12);
  // The orthogonal model bends the same pixels by millimetres; its RMS matches a computation
  // written out from the formulas.
  EXPECT_GT(c.rms_orthogonal_m, 2e-4);  // 0.47 mm here, against < 1 nm under the mirror model
  EXPECT_NEAR(c.rms_orthogonal_m, independentOrthogonalRms(img, idx, p), 1e-9);
  EXPECT_GE(c.max_orthogonal_m, c.rms_orthogonal_m);
  ASSERT_EQ(c.residuals_mirror_m.size(), idx.size());
  double s = 0;
  for (double r : c.residuals_orthogonal_m) s += r * r;
  EXPECT_NEAR(std::sqrt(s / idx.size()), c.rms_orthogonal_m, 1e-12);

  std::vector<std::size_t> bad = {img.index(0, 0)};  // no valid range there
  EXPECT_THROW(checkPlane(img, bad, p, "exact.range", "wall"), InputError);
}

TEST(ReportPlanes, AnglesBetweenPlanesUnderTheMirrorModelAreTheTrueOnes) {
  const ScannerParams p = truth();
  const ScannerModel m(p);
  const Eigen::Vector3d na = Eigen::Vector3d(0.0, 0.0, 1.0);
  const double known = 35.0;
  const Eigen::Vector3d nb(std::sin(deg2rad(known)), 0.0, std::cos(deg2rad(known)));
  std::vector<std::size_t> ia, ib;
  const RangeImage a = exactPlaneImage(m, planeThrough(na, 3.0), 100, 400, 50, 250, ia);
  const RangeImage b = exactPlaneImage(m, planeThrough(nb, 2.5), 100, 400, 260, 460, ib);
  const PlaneCheck ca = checkPlane(a, ia, p, "pair", "a"), cb = checkPlane(b, ib, p, "pair", "b");
  const AngleCheck ac = checkAngle(ca, cb, known);
  EXPECT_EQ(ac.a, "a");
  EXPECT_EQ(ac.b, "b");
  EXPECT_NEAR(ac.mirror_deg, known, 1e-7);
  EXPECT_NEAR(ac.orthogonal_deg, rad2deg(segcompAngle(ca.orthogonal_plane.normal, cb.orthogonal_plane.normal)), 1e-12);
  EXPECT_GT(std::fabs(ac.orthogonal_deg - known), 1e-3);  // the simple model distorts the angle
}

TEST(ReportTargets, ResidualsAreZeroForExactTargetsAndRankedWorstFirst) {
  const ScannerParams p = truth();
  const ScannerModel m(p);
  std::vector<FovTarget> targets;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      FovTarget t;
      t.id = "t" + std::to_string(i) + std::to_string(j);
      t.row = 40 + 140.3 * i;
      t.col = 35 + 141.7 * j;
      t.range_units = 1200 + 100 * i;
      t.position_m = m.toPoint(t.row, t.col, t.range_units);
      targets.push_back(t);
    }
  std::vector<TargetCheck> c = checkTargets(targets, p);
  ASSERT_EQ(c.size(), targets.size());
  for (const TargetCheck& t : c) {
    EXPECT_LT(t.residual_px, 1e-6) << t.id;
    EXPECT_LT(std::fabs(t.range_residual_m), 1e-9) << t.id;
  }
  targets[5].col += 0.5;          // found half a pixel to the right
  targets[9].range_units += 10;   // ranged 10 units long
  targets[2].range_units = std::numeric_limits<double>::quiet_NaN();
  c = checkTargets(targets, p);
  EXPECT_EQ(c.front().id, targets[5].id);
  EXPECT_NEAR(c.front().col_residual_px, -0.5, 1e-6);
  EXPECT_NEAR(c.front().residual_deg, 0.5 * rad2deg(p.h_fov_rad) / (p.cols - 1), 1e-6);
  for (const TargetCheck& t : c) {
    if (t.id == targets[9].id) {
      EXPECT_NEAR(t.range_residual_m, -10 * p.range_unit_m, 1e-9);
    }
    if (t.id == targets[2].id) {
      EXPECT_TRUE(std::isnan(t.range_residual_m));
    }
  }
  targets[3].position_m.z() = -1.0;
  try {
    checkTargets(targets, p);
    ADD_FAILURE() << "a target behind the scanner was accepted";
  } catch (const DegenerateError& e) {
    EXPECT_NE(std::string(e.what()).find(targets[3].id), std::string::npos) << e.what();
  }
}

namespace {

ReportInputs smallInputs() {
  ReportInputs in;
  in.model_name = "cal.yaml";
  in.model = truth();
  in.model.h_fov_rad += deg2rad(0.2);
  in.start_name = "perceptron5000-paper";
  in.start = truth();
  PlaneCheck a;
  a.image = "room.range";
  a.id = "floor";
  a.points = 1000;
  a.rms_mirror_m = 0.002;
  a.max_mirror_m = 0.007;
  a.rms_orthogonal_m = 0.006;
  a.max_orthogonal_m = 0.02;
  PlaneCheck b = a;
  b.id = "<b>wall";
  b.rms_mirror_m = 0.0025;
  in.planes = {a, b};
  in.angles = {AngleCheck{"room.range", "floor", "<b>wall", 90.0, 89.8, 88.0}};
  TargetCheck t;
  t.id = "t1";
  t.residual_px = 0.3;
  t.range_residual_m = std::numeric_limits<double>::quiet_NaN();
  TargetCheck u = t;
  u.id = "t2";
  u.residual_px = 0.4;
  in.targets = {u, t};
  return in;
}

const Verdict* find(const std::vector<Verdict>& v, const std::string& prefix) {
  for (const Verdict& x : v)
    if (x.check.rfind(prefix, 0) == 0) return &x;
  return nullptr;
}

}  // namespace

TEST(ReportVerdicts, EachCheckUsesItsThreshold) {
  ReportInputs in = smallInputs();
  std::vector<Verdict> v = verdicts(in);
  const Verdict* plane = find(v, "worst plane RMS");
  ASSERT_NE(plane, nullptr);
  EXPECT_DOUBLE_EQ(plane->value, 0.0025);
  EXPECT_DOUBLE_EQ(plane->threshold, 0.004);
  EXPECT_TRUE(plane->pass);
  const Verdict* ratio = find(v, "mean plane RMS, orthogonal / mirror");
  ASSERT_NE(ratio, nullptr);
  EXPECT_NEAR(ratio->value, 0.012 / 0.0045, 1e-12);
  EXPECT_TRUE(ratio->pass);
  const Verdict* angle = find(v, "worst angle error");
  ASSERT_NE(angle, nullptr);
  EXPECT_NEAR(angle->value, 0.2, 1e-12);
  EXPECT_TRUE(angle->pass);
  const Verdict* tg = find(v, "RMS target pixel residual");
  ASSERT_NE(tg, nullptr);
  EXPECT_NEAR(tg->value, std::sqrt((0.09 + 0.16) / 2), 1e-12);
  EXPECT_EQ(find(v, "RMS residual of the range-fit"), nullptr);  // no range report given

  in.thresholds.plane_rms_m = 0.0024;
  in.thresholds.angle_error_deg = 0.1;
  in.thresholds.target_rms_px = 0.3;
  in.missing_planes = {"room.range: box"};
  v = verdicts(in);
  EXPECT_FALSE(find(v, "worst plane RMS")->pass);
  EXPECT_FALSE(find(v, "worst angle error")->pass);
  EXPECT_FALSE(find(v, "RMS target pixel residual")->pass);
  EXPECT_FALSE(find(v, "validation planes found")->pass);
}

TEST(ReportJson, HasTheRequiredKeysAndTakesSigmasOnlyForTheSameValues) {
  ReportInputs in = smallInputs();
  const double h_deg = rad2deg(in.model.h_fov_rad);
  in.refine_json = json{{"parameters",
                         {{"H", {{"value", h_deg}, {"sigma", 0.01}, {"unit", "deg"}}},
                          {"r0", {{"value", 999.0}, {"sigma", 1.5}, {"unit", "range units"}}}}},
                        {"estimates", json::array()},
                        {"correlation", {{"names", json::array()}, {"matrix", json::array()}}},
                        {"sigma0", 1.0},
                        {"converged", true}}
                       .dump();
  in.plots = {"planes_mirror.png"};
  const json j = json::parse(qualityReportJson(in));
  for (const char* k : {"parameters", "changes", "range_fit", "targets", "planes", "angles", "verdicts", "plots", "notes"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_DOUBLE_EQ(j["parameters"]["H"]["value"].get<double>(), h_deg);
  EXPECT_DOUBLE_EQ(j["parameters"]["H"]["sigma"].get<double>(), 0.01);
  EXPECT_EQ(j["parameters"]["H"]["unit"], "deg");
  EXPECT_TRUE(j["parameters"]["r0"]["sigma"].is_null());  // the report's r0 is another value
  EXPECT_TRUE(j["parameters"]["V"]["sigma"].is_null());
  EXPECT_EQ(j["notes"].size(), 1u);
  bool h_change = false;
  for (const json& c : j["changes"])
    if (c["name"] == "H") h_change = std::fabs(c["change"].get<double>() - 0.2) < 1e-9;
  EXPECT_TRUE(h_change);
  ASSERT_EQ(j["planes"].size(), 2u);
  for (const char* k : {"image", "id", "points", "rms_m", "max_m"}) EXPECT_TRUE(j["planes"][0].contains(k)) << k;
  EXPECT_DOUBLE_EQ(j["planes"][0]["rms_m"]["orthogonal"].get<double>(), 0.006);
  EXPECT_DOUBLE_EQ(j["planes"][1]["max_m"]["mirror"].get<double>(), 0.007);
  ASSERT_EQ(j["angles"].size(), 1u);
  for (const char* k : {"image", "a", "b", "known_deg", "measured_deg"}) EXPECT_TRUE(j["angles"][0].contains(k)) << k;
  EXPECT_DOUBLE_EQ(j["angles"][0]["measured_deg"]["orthogonal"].get<double>(), 88.0);
  EXPECT_EQ(j["targets"][0]["id"], "t2");
  EXPECT_TRUE(j["targets"][0]["range_residual_m"].is_null());

  const std::string html = qualityReportHtml(qualityReportJson(in));
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("<img src=\"planes_mirror.png\""), std::string::npos);
  EXPECT_NE(html.find("&lt;b&gt;wall"), std::string::npos);
  EXPECT_EQ(html.find("<b>wall"), std::string::npos);
  EXPECT_NE(html.find("Verdicts"), std::string::npos);
  EXPECT_NE(html.find("</html>"), std::string::npos);
}

TEST(ReportJson, StepReportsCarryTheTablesRoundsAndCorrelations) {
  using namespace rangenav::testfit;
  const Dataset d = makeDataset(truthParams(), startParams(), Noise{}, 7);
  const AlternatingResult a = calibrateAlternating(d.sets, d.targets, startParams());
  const json r = json::parse(rangeReportJson(a.range, {}, &a));
  EXPECT_EQ(r["fit"]["table"].size(), a.range.fit.table.size());
  EXPECT_EQ(r["alternation"]["rounds"].size(), a.rounds.size());
  EXPECT_DOUBLE_EQ(r["parameters"]["r0"]["sigma"].get<double>(), a.range.fit.standoff_sigma_units);
  EXPECT_DOUBLE_EQ(r["parameters"]["H0"]["value"].get<double>(), rad2deg(a.params.h_offset_rad));
  EXPECT_NEAR(r["parameters"]["V"]["sigma"].get<double>(), rad2deg(a.fov.v_fov_sigma), 1e-15);
  EXPECT_TRUE(r["parameters"]["h1"]["sigma"].is_null());
  EXPECT_EQ(r["fov"]["residuals"].size(), d.targets.size());

  const json f = json::parse(fovReportJson(a.fov));
  EXPECT_DOUBLE_EQ(f["rms_px"].get<double>(), a.fov.rms_px);
  EXPECT_EQ(f["residuals"][0]["id"], a.fov.residuals[0].id);

  const RefineResult rr = refineCalibration(d.targets, {}, a.params);
  const json j = json::parse(refineReportJson(rr));
  const std::size_t n = rr.estimated.size();
  ASSERT_EQ(j["correlation"]["names"].size(), n);
  ASSERT_EQ(j["correlation"]["matrix"].size(), n);
  for (std::size_t i = 0; i < n; ++i) EXPECT_NEAR(j["correlation"]["matrix"][i][i].get<double>(), 1.0, 1e-12);
  std::size_t held = 0;
  for (const json& e : j["estimates"])
    if (!e["estimated"].get<bool>()) {
      ++held;
      EXPECT_FALSE(e["held_reason"].get<std::string>().empty()) << e["name"];
      EXPECT_TRUE(j["parameters"][e["name"].get<std::string>()]["sigma"].is_null());
    }
  EXPECT_EQ(held + n, allRefineParams().size());
}
