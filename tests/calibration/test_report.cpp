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

/// RMS of the orthogonal-model points of the pixels, written out from docs/camera-model.md §1 (p = R d),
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

// ---------------------------------------------------------------------------------------------
// Provenance, uncertainty, truth and the new report sections.

TEST(ReportProvenance, Sha256AndBase64MatchTheStandardVectors) {
  // FIPS 180-2 and RFC 4648 test vectors.
  EXPECT_EQ(sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(base64Encode(""), "");
  EXPECT_EQ(base64Encode("f"), "Zg==");
  EXPECT_EQ(base64Encode("fo"), "Zm8=");
  EXPECT_EQ(base64Encode("foobar"), "Zm9vYmFy");
  EXPECT_EQ(base64Encode(std::string("\0\xff", 2)), "AP8=");
}

namespace {

/// Position error at one pixel by a direct propagation: forward differences with another step,
/// J C J^T summed over the three axes.
double directSigma(const ScannerParams& model, const ParameterCovariance& c, int row, int col, double r) {
  const std::size_t n = c.params.size();
  std::vector<Eigen::Vector3d> d(n);
  const Eigen::Vector3d p0 = ScannerModel(model).toPoint(row, col, r);
  for (std::size_t j = 0; j < n; ++j) {
    ScannerParams q = model;
    const double x = getParam(model, c.params[j]);
    const double h = 1e-7 * std::max(1.0, std::fabs(x));
    setParam(q, c.params[j], x + h);
    d[j] = (ScannerModel(q).toPoint(row, col, r) - p0) / h;
  }
  double var = 0;
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = 0; b < n; ++b)
      var += d[a].dot(d[b]) * c.covariance(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b));
  return std::sqrt(var);
}

}  // namespace

TEST(ReportUncertainty, MapIsTheDirectJacobianPropagationAtEveryPixelChecked) {
  const ScannerParams m = truth();
  ParameterCovariance c;
  c.params = {RefineParam::HFov, RefineParam::HOffset, RefineParam::VFov, RefineParam::VOffset, RefineParam::Standoff,
              RefineParam::RangeUnit};
  Eigen::VectorXd s(6);
  s << deg2rad(0.01), deg2rad(0.004), deg2rad(0.012), deg2rad(0.005), 0.3, 2e-7;
  Eigen::MatrixXd R = Eigen::MatrixXd::Identity(6, 6);
  R(0, 1) = R(1, 0) = 0.6;
  R(4, 5) = R(5, 4) = -0.9;
  c.covariance = s.asDiagonal() * R * s.asDiagonal();
  c.source = "test";
  const double range_m = 4.0;
  const UncertaintyMap u = uncertaintyMap(m, c, range_m);
  ASSERT_EQ(u.sigma_m.size(), static_cast<std::size_t>(m.rows * m.cols));
  EXPECT_EQ(u.parameters.size(), 6u);
  const double r = range_m / m.range_unit_m - m.standoff_units;
  for (const auto& px : {std::pair<int, int>{0, 0}, {m.rows / 2, m.cols / 2}, {m.rows - 1, 17}, {123, m.cols - 1}}) {
    const double want = directSigma(m, c, px.first, px.second, r);
    const double got = u.sigma_m[static_cast<std::size_t>(px.first * m.cols + px.second)];
    EXPECT_NEAR(got / want, 1.0, 1e-4) << px.first << "," << px.second;
    EXPECT_NEAR(pointSigma(m, c, px.first, px.second, r), got, 1e-12);
  }
  // Only r0 uncertain: the point moves along its ray by sigma(r0) * delta, everywhere.
  ParameterCovariance r0;
  r0.params = {RefineParam::Standoff};
  r0.covariance = Eigen::MatrixXd::Constant(1, 1, 0.25);
  const UncertaintyMap ur = uncertaintyMap(m, r0, range_m);
  EXPECT_NEAR(ur.min_m, 0.5 * m.range_unit_m, 1e-9);
  EXPECT_NEAR(ur.max_m, 0.5 * m.range_unit_m, 1e-9);
  EXPECT_LE(u.min_m, u.median_m);
  EXPECT_LE(u.median_m, u.max_m);
  EXPECT_THROW(uncertaintyMap(m, ParameterCovariance{}, range_m), InputError);
  EXPECT_THROW(uncertaintyMap(m, c, 0.5), InputError);  // inside the standoff
}

TEST(ReportUncertainty, CovarianceComesFromTheRefineReportElseTheRangeAndFovBlocks) {
  using namespace rangenav::testfit;
  const Dataset d = makeDataset(truthParams(), startParams(), Noise{}, 7);
  const AlternatingResult a = calibrateAlternating(d.sets, d.targets, startParams());
  const std::string range = rangeReportJson(a.range, {}, &a);
  // Without a refine report: (r0, delta) from the range fit, (H, H0), (V, V0) from the FOV step.
  const ParameterCovariance b = covarianceFromReports(range, "", "", a.params);
  ASSERT_EQ(b.params.size(), 6u);
  EXPECT_EQ(b.source, "range + fov");
  EXPECT_EQ(b.params[0], RefineParam::Standoff);
  EXPECT_NEAR(std::sqrt(b.covariance(0, 0)), a.range.fit.standoff_sigma_units, 1e-12);
  EXPECT_NEAR(b.covariance(0, 1) / std::sqrt(b.covariance(0, 0) * b.covariance(1, 1)), a.range.fit.correlation, 1e-12);
  EXPECT_NEAR(std::sqrt(b.covariance(2, 2)), a.fov.h_fov_sigma, 1e-12);
  EXPECT_NEAR(b.covariance(2, 3) / std::sqrt(b.covariance(2, 2) * b.covariance(3, 3)), a.fov.h_correlation, 1e-12);
  EXPECT_EQ(b.covariance(0, 2), 0.0);
  // A report of another model is not used.
  ScannerParams other = a.params;
  other.standoff_units += 1;
  EXPECT_EQ(covarianceFromReports(range, "", "", other).params.size(), 4u);
  // The refine report's full matrix, back in SI units.
  const RefineResult rr = refineCalibration(d.targets, {}, a.params);
  const ParameterCovariance f = covarianceFromReports(range, "", refineReportJson(rr), rr.params);
  EXPECT_EQ(f.source, "refine");
  ASSERT_EQ(f.params, rr.estimated);
  for (Eigen::Index i = 0; i < rr.covariance.rows(); ++i)
    for (Eigen::Index k = 0; k < rr.covariance.cols(); ++k)
      EXPECT_NEAR(f.covariance(i, k), rr.covariance(i, k), 1e-12 * std::sqrt(rr.covariance(i, i) * rr.covariance(k, k)));
}

TEST(ReportJson, TruthCountsCoefficientsLeftOutTargetsAndTheOrthogonalAngleVerdict) {
  ReportInputs in = smallInputs();
  in.planes[0].mirror_plane.normal = Eigen::Vector3d(0, 1, 0);
  in.planes[0].mirror_plane.d = -1.25;
  in.refine_json = json{{"parameters", {{"H", {{"value", rad2deg(in.model.h_fov_rad)}, {"sigma", 0.05}, {"unit", "deg"}}}}},
                        {"estimates", json::array()},
                        {"correlation", {{"names", json::array()}, {"matrix", json::array()}}},
                        {"groups", json::array({{{"name", "target pixels"}, {"residuals", 70}, {"chi2", 66.5},
                                                 {"redundancy", 63.0}, {"chi2_per_dof", 66.5 / 63.0}}})},
                        {"residuals", 100},
                        {"unknowns", 6},
                        {"sigma0", 1.0},
                        {"converged", true}}
                       .dump();
  in.truth = truth();
  in.truth_name = "truth.yaml";
  in.targets_json = R"({"skipped": [{"id": "t9", "line": 4, "row": 3.0, "col": 100.0, "reason": "too close"}]})";
  in.missing_planes = {"room.range: box"};
  in.provenance.version = "9.9.9";
  in.provenance.date_utc = "2026-12-17T05:00:00Z";
  in.provenance.command_line = "rangenav report --model cal.yaml";
  in.provenance.inputs = {{"model", "cal.yaml", sha256Hex("x"), 1}};
  const json j = json::parse(qualityReportJson(in));
  // Truth: H is 0.2 deg off with sigma 0.05 deg: 4 sigma.
  EXPECT_NEAR(j["truth"]["parameters"]["H"]["error"].get<double>(), 0.2, 1e-9);
  EXPECT_NEAR(j["truth"]["parameters"]["H"]["error_in_sigma"].get<double>(), 4.0, 1e-6);
  EXPECT_TRUE(j["truth"]["parameters"]["V"]["error_in_sigma"].is_null());  // no sigma for V
  EXPECT_EQ(j["truth"]["parameters"]["V"]["error"].get<double>(), 0.0);
  // Plane coefficients of both models.
  EXPECT_EQ(j["planes"][0]["coefficients"]["mirror"]["normal"], json::array({0.0, 1.0, 0.0}));
  EXPECT_EQ(j["planes"][0]["coefficients"]["mirror"]["d_m"].get<double>(), -1.25);
  EXPECT_TRUE(j["planes"][0]["coefficients"]["orthogonal"].contains("normal"));
  // Counts are integers; the orthogonal angle verdict is there for comparison only.
  bool saw_count = false, saw_ortho = false;
  for (const json& v : j["verdicts"]) {
    if (v["count"].get<bool>()) {
      saw_count = true;
      EXPECT_TRUE(v["value"].is_number_integer()) << v;
      EXPECT_EQ(v["value"].get<int>(), 1);
    }
    if (v["check"].get<std::string>().find("orthogonal model (same parameters") != std::string::npos) {
      saw_ortho = true;
      EXPECT_NEAR(v["value"].get<double>(), 2.0, 1e-12);
      EXPECT_FALSE(v["pass"].get<bool>());
      EXPECT_TRUE(v["informative"].get<bool>());
    }
  }
  EXPECT_TRUE(saw_count);
  EXPECT_TRUE(saw_ortho);
  EXPECT_FALSE(j["all_pass"].get<bool>());  // the missing plane, not the orthogonal angle
  in.missing_planes.clear();
  EXPECT_TRUE(json::parse(qualityReportJson(in))["all_pass"].get<bool>());
  in.missing_planes = {"room.range: box"};
  EXPECT_EQ(j["targets_left_out"][0]["id"], "t9");
  EXPECT_EQ(j["refinement"]["groups"][0]["name"], "target pixels");
  EXPECT_EQ(j["provenance"]["inputs"][0]["sha256"].get<std::string>().size(), 64u);

  // HTML: the sections, counts as counts, plots inlined.
  const std::vector<ReportPlot> plots = {{"a.png", "caption <a>", std::string("\x89PNG\r\n", 6)}};
  const std::string html = qualityReportHtml(qualityReportJson(in), plots);
  for (const char* s : {"<h2>Provenance</h2>", "9.9.9", "rangenav report --model cal.yaml", "<h2>Targets left out</h2>",
                        "&chi;&sup2; / dof", "<td>1.056</td>", "error [sigma]", "<td>4.00</td>",
                        "src=\"data:image/png;base64,iVBORw0K\"", "caption &lt;a&gt;", "(for comparison)"})
    EXPECT_NE(html.find(s), std::string::npos) << s;
  EXPECT_NE(html.find("<td>1</td><td>&lt;=</td><td>0</td>"), std::string::npos);  // the missing-plane count
}
