#include "calibration/Report.hpp"

#include <nlohmann/json.hpp>
#include <openssl/evp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>

#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Json.hpp"

namespace rangenav {

using nlohmann::json;

namespace {

json numberOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

/// A plane n . p = d as {"normal": [nx, ny, nz], "d_m": d}.
json planeJson(const Plane& p) { return {{"normal", {p.normal.x(), p.normal.y(), p.normal.z()}}, {"d_m", p.d}}; }

/// Display value of a RefineParam (SI) value: rad -> deg, the rest unchanged.
double toDisplay(RefineParam p, double v) {
  return unitOf(p) == "rad" ? rad2deg(v) : v;
}
std::string displayUnit(RefineParam p) { return unitOf(p) == "rad" ? "deg" : unitOf(p); }

json parametersObject(const ScannerParams& p, const std::map<std::string, double>& sigmas) {
  json out = json::object();
  for (const ReportParameter& d : displayParameters(p)) {
    const auto it = sigmas.find(d.name);
    out[d.name] = {{"value", d.value}, {"sigma", it == sigmas.end() ? json(nullptr) : json(it->second)}, {"unit", d.unit}};
  }
  return out;
}

json fovObject(const FovResult& f) {
  json res = json::array();
  for (const FovTargetResidual& r : f.residuals)
    res.push_back({{"id", r.id},
                   {"row", r.row},
                   {"col", r.col},
                   {"alpha_deg", rad2deg(r.alpha)},
                   {"beta_deg", rad2deg(r.beta)},
                   {"alpha_residual_deg", r.alpha_residual_deg},
                   {"beta_residual_deg", r.beta_residual_deg},
                   {"col_residual_px", r.col_residual_px},
                   {"row_residual_px", r.row_residual_px},
                   {"residual_deg", r.residual_deg},
                   {"residual_px", r.residual_px}});
  const std::map<std::string, double> sig = {{"H", rad2deg(f.h_fov_sigma)},
                                             {"V", rad2deg(f.v_fov_sigma)},
                                             {"H0", rad2deg(f.h_offset_sigma)},
                                             {"V0", rad2deg(f.v_offset_sigma)}};
  return {{"step", "fov"},
          {"parameters", parametersObject(f.params, sig)},
          {"h_correlation", f.h_correlation},
          {"v_correlation", f.v_correlation},
          {"rms_alpha_deg", f.rms_alpha_deg},
          {"rms_beta_deg", f.rms_beta_deg},
          {"rms_px", f.rms_px},
          {"targets", static_cast<int>(f.residuals.size())},
          {"max_angle_iterations", f.max_angle_iterations},
          {"residuals", res}};
}

json rangeFitObject(const RangeFitResult& f) {
  json table = json::array();
  for (const RangeTableRow& r : f.table)
    table.push_back({{"distance_m", r.distance_m},
                     {"range_units", r.range_units},
                     {"images", r.images},
                     {"spread_units", r.spread_units},
                     {"residual_units", r.residual_units},
                     {"lmeds_residual_units", r.lmeds_residual_units},
                     {"inlier", r.inlier}});
  return {{"standoff_units", f.standoff_units},
          {"standoff_sigma_units", f.standoff_sigma_units},
          {"range_unit_m", f.range_unit_m},
          {"range_unit_sigma_m", f.range_unit_sigma_m},
          {"slope_units_per_m", f.slope_units_per_m},
          {"correlation", f.correlation},
          {"lmeds_scale_units", f.lmeds_scale_units},
          {"rms_units", f.rms_units},
          {"inliers", f.inliers},
          {"distances", static_cast<int>(f.table.size())},
          {"table", table}};
}

std::string fmt(double v, int prec) {
  if (!std::isfinite(v)) return "&ndash;";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}
std::string fmtJ(const json& v, int prec) { return v.is_number() ? fmt(v.get<double>(), prec) : "&ndash;"; }

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}

int precisionFor(const std::string& name) {
  if (name == "delta") return 9;
  if (name == "r0") return 3;
  if (name == "h1" || name == "h2" || name == "l") return 5;
  return 4;
}

}  // namespace

std::vector<ReportParameter> displayParameters(const ScannerParams& p) {
  std::vector<ReportParameter> out;
  for (RefineParam rp : allRefineParams()) out.push_back({toString(rp), displayUnit(rp), toDisplay(rp, getParam(p, rp))});
  return out;
}

// ---------------------------------------------------------------------------------------------
// Step reports.

std::string rangeReportJson(const RangeCalibrationResult& range, const std::vector<std::string>& image_names,
                            const AlternatingResult* alternating) {
  std::map<std::string, double> sig = {{"r0", range.fit.standoff_sigma_units}, {"delta", range.fit.range_unit_sigma_m}};
  const ScannerParams& final_params = alternating ? alternating->params : range.params;
  if (alternating) {
    const FovResult& f = alternating->fov;
    sig["H"] = rad2deg(f.h_fov_sigma);
    sig["V"] = rad2deg(f.v_fov_sigma);
    sig["H0"] = rad2deg(f.h_offset_sigma);
    sig["V0"] = rad2deg(f.v_offset_sigma);
  }
  json samples = json::array();
  for (std::size_t i = 0; i < range.samples.size(); ++i)
    samples.push_back({{"image", i < image_names.size() ? image_names[i] : std::to_string(i)},
                       {"distance_m", range.samples[i].distance_m},
                       {"centre_median_units", range.samples[i].range_units},
                       {"axis_correction_units", range.samples[i].axis_correction_units}});
  json j = {{"step", "range"},
            {"parameters", parametersObject(final_params, sig)},
            {"centre_pixel", {{"row", range.centre_row}, {"col", range.centre_col}}},
            {"most_consistent_median", "median of the images' 7x7 centre medians (reduced to the centre ray) at each distance"},
            {"fit", rangeFitObject(range.fit)},
            {"samples", samples}};
  if (alternating) {
    json rounds = json::array();
    for (const AlternatingRound& r : alternating->rounds)
      rounds.push_back({{"round", r.round},
                        {"centre_row", r.centre_row},
                        {"centre_col", r.centre_col},
                        {"r0", r.standoff_units},
                        {"delta", r.range_unit_m},
                        {"H_deg", rad2deg(r.h_fov_rad)},
                        {"V_deg", rad2deg(r.v_fov_rad)},
                        {"H0_deg", rad2deg(r.h_offset_rad)},
                        {"V0_deg", rad2deg(r.v_offset_rad)},
                        {"max_offset_change_deg", rad2deg(r.max_offset_change_rad)},
                        {"r0_change_units", r.standoff_change_units},
                        {"delta_change_relative", r.range_unit_change}});
    j["alternation"] = {{"rounds", rounds}, {"converged", alternating->converged}};
    j["fov"] = fovObject(alternating->fov);
  }
  return dumpJson(j) + "\n";
}

std::string fovReportJson(const FovResult& fov) { return dumpJson(fovObject(fov)) + "\n"; }

std::string refineReportJson(const RefineResult& r) {
  std::map<std::string, double> sig;
  json params = json::array();
  std::vector<std::string> fixed_names;
  for (const RefinedParameter& p : r.parameters) {
    if (p.estimated) sig[p.name] = toDisplay(p.which, p.sigma);
    params.push_back({{"name", p.name},
                      {"unit", displayUnit(p.which)},
                      {"start", toDisplay(p.which, p.start)},
                      {"value", toDisplay(p.which, p.value)},
                      {"sigma", p.estimated ? json(toDisplay(p.which, p.sigma)) : json(nullptr)},
                      {"estimated", p.estimated},
                      {"held_reason", p.held_reason}});
  }
  json names = json::array();
  for (RefineParam e : r.estimated) names.push_back(toString(e));
  json corr = json::array();
  for (Eigen::Index i = 0; i < r.correlation.rows(); ++i) {
    json row = json::array();
    for (Eigen::Index k = 0; k < r.correlation.cols(); ++k) row.push_back(r.correlation(i, k));
    corr.push_back(row);
  }
  json cov = json::array();
  for (Eigen::Index i = 0; i < r.covariance.rows(); ++i) {
    json row = json::array();
    for (Eigen::Index k = 0; k < r.covariance.cols(); ++k)
      row.push_back(toDisplay(r.estimated[static_cast<std::size_t>(i)], toDisplay(r.estimated[static_cast<std::size_t>(k)],
                                                                                  r.covariance(i, k))));
    cov.push_back(row);
  }
  json groups = json::array();
  for (const ObservationGroup& g : r.groups)
    groups.push_back({{"name", g.name},
                      {"residuals", g.residuals},
                      {"chi2", g.chi2},
                      {"redundancy", g.redundancy},
                      {"chi2_per_dof", g.redundancy > 0 ? json(g.chi2 / g.redundancy) : json(nullptr)}});
  json planes = json::array();
  for (const RefinedPlane& p : r.planes)
    planes.push_back({{"image", p.name},
                      {"points", p.points},
                      {"rms_m", p.rms_m},
                      {"normal", {p.plane.normal.x(), p.plane.normal.y(), p.plane.normal.z()}},
                      {"d_m", p.plane.d},
                      {"samples", p.samples}});
  json j = {{"step", "refine"},
            {"parameters", parametersObject(r.params, sig)},
            {"estimates", params},
            {"correlation", {{"names", names}, {"matrix", corr}}},
            {"covariance", {{"names", names}, {"unit", "display units (deg, range units, m) squared"}, {"matrix", cov}}},
            {"groups", groups},
            {"sigma0", r.sigma0},
            {"rms_pixel_px", r.rms_pixel_px},
            {"rms_target_range_m", r.rms_target_range_m},
            {"rms_plane_m", r.rms_plane_m},
            {"cost_start", r.cost_start},
            {"cost_final", r.cost_final},
            {"residuals", r.residuals},
            {"unknowns", r.unknowns},
            {"solves", r.solves},
            {"function_evaluations", r.function_evaluations},
            {"converged", r.converged},
            {"status", r.status},
            {"planes", planes}};
  return dumpJson(j) + "\n";
}

// ---------------------------------------------------------------------------------------------
// Checks.

PlaneCheck checkPlane(const RangeImage& image, const std::vector<std::size_t>& indices, const ScannerParams& calibrated,
                      const std::string& image_name, const std::string& id) {
  ScannerParams mp = calibrated, op = calibrated;
  mp.model = ModelKind::Mirror;
  op.model = ModelKind::Orthogonal;
  const ScannerModel mirror(mp), ortho(op);
  PlaneCheck c;
  c.image = image_name;
  c.id = id;
  c.indices = indices;
  std::vector<Eigen::Vector3d> pm, po;
  pm.reserve(indices.size());
  po.reserve(indices.size());
  for (std::size_t i : indices) {
    if (i >= image.size() || !image.valid[i])
      throw InputError(image_name + ": plane '" + id + "': pixel index " + std::to_string(i) +
                       " is outside the image or has no valid range");
    const double row = static_cast<double>(i / static_cast<std::size_t>(image.cols));
    const double col = static_cast<double>(i % static_cast<std::size_t>(image.cols));
    pm.push_back(mirror.toPoint(row, col, image.range[i]));
    po.push_back(ortho.toPoint(row, col, image.range[i]));
  }
  c.points = indices.size();
  c.mirror_plane = fitPlaneLeastSquares(pm);
  c.orthogonal_plane = fitPlaneLeastSquares(po);
  const PlaneFitStats sm = planeResiduals(c.mirror_plane, pm), so = planeResiduals(c.orthogonal_plane, po);
  c.rms_mirror_m = sm.rms_m;
  c.max_mirror_m = sm.max_m;
  c.rms_orthogonal_m = so.rms_m;
  c.max_orthogonal_m = so.max_m;
  c.residuals_mirror_m.reserve(pm.size());
  c.residuals_orthogonal_m.reserve(po.size());
  for (std::size_t k = 0; k < pm.size(); ++k) {
    c.residuals_mirror_m.push_back(c.mirror_plane.distance(pm[k]));
    c.residuals_orthogonal_m.push_back(c.orthogonal_plane.distance(po[k]));
    const double range = pm[k].norm();
    c.range_m.push_back(range);
    const double cosi = range > 0 ? std::fabs(pm[k].dot(c.mirror_plane.normal)) / range : 1.0;
    c.incidence_deg.push_back(rad2deg(std::acos(std::min(1.0, cosi))));
  }
  return c;
}

AngleCheck checkAngle(const PlaneCheck& a, const PlaneCheck& b, double known_deg) {
  AngleCheck c;
  c.image = a.image;
  c.a = a.id;
  c.b = b.id;
  c.known_deg = known_deg;
  c.mirror_deg = rad2deg(segcompAngle(a.mirror_plane.normal, b.mirror_plane.normal));
  c.orthogonal_deg = rad2deg(segcompAngle(a.orthogonal_plane.normal, b.orthogonal_plane.normal));
  return c;
}

std::vector<TargetCheck> checkTargets(const std::vector<FovTarget>& targets, const ScannerParams& params) {
  const ScannerModel model(params);
  std::vector<TargetCheck> out;
  for (const FovTarget& t : targets) {
    PixelCoordinate pc{};
    try {
      pc = model.fromPoint(t.position_m);
    } catch (const DegenerateError& e) {
      throw DegenerateError("target '" + t.id + "': " + e.what());
    }
    TargetCheck c;
    c.id = t.id;
    c.row = t.row;
    c.col = t.col;
    c.row_residual_px = pc.row - t.row;
    c.col_residual_px = pc.col - t.col;
    c.residual_px = std::hypot(c.row_residual_px, c.col_residual_px);
    c.residual_deg = rad2deg(std::hypot(model.alpha(pc.col) - model.alpha(t.col), model.beta(pc.row) - model.beta(t.row)));
    c.range_residual_m = std::isfinite(t.range_units) ? (pc.range_units - t.range_units) * params.range_unit_m
                                                      : std::numeric_limits<double>::quiet_NaN();
    out.push_back(c);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const TargetCheck& a, const TargetCheck& b) { return a.residual_px > b.residual_px; });
  return out;
}

// ---------------------------------------------------------------------------------------------
// Provenance.

std::string sha256Hex(const std::string& bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), md, &len, EVP_sha256(), nullptr) != 1)
    throw IoError("SHA-256: OpenSSL's EVP_Digest failed");
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned int i = 0; i < len; ++i) {
    out += hex[md[i] >> 4];
    out += hex[md[i] & 15];
  }
  return out;
}

std::string base64Encode(const std::string& bytes) {
  std::string out(4 * ((bytes.size() + 2) / 3) + 1, '\0');
  const int n = EVP_EncodeBlock(reinterpret_cast<unsigned char*>(&out[0]),
                                reinterpret_cast<const unsigned char*>(bytes.data()), static_cast<int>(bytes.size()));
  out.resize(static_cast<std::size_t>(n));
  return out;
}

ReportInputFile describeInputFile(const std::string& role, const std::string& file) {
  const std::string bytes = readFile(file);
  return {role, file, sha256Hex(bytes), static_cast<std::uintmax_t>(bytes.size())};
}

// ---------------------------------------------------------------------------------------------
// Uncertainty.

namespace {

std::optional<RefineParam> paramNamed(const std::string& name) {
  for (RefineParam p : allRefineParams())
    if (toString(p) == name) return p;
  return std::nullopt;
}

double displayToSi(RefineParam p) { return unitOf(p) == "rad" ? kPi / 180.0 : 1.0; }

/// Whether the report's display value of `name` is the model's.
bool sameValue(const json& parameters, const std::string& name, const ScannerParams& model) {
  if (!parameters.contains(name)) return false;
  const std::optional<RefineParam> p = paramNamed(name);
  const double v = parameters[name]["value"].get<double>(), m = toDisplay(*p, getParam(model, *p));
  return std::fabs(v - m) <= 1e-9 * std::max(1.0, std::fabs(m));
}

}  // namespace

ParameterCovariance covarianceFromReports(const std::string& range_json, const std::string& fov_json,
                                          const std::string& refine_json, const ScannerParams& model) {
  ParameterCovariance out;
  if (!refine_json.empty()) {
    const json r = json::parse(refine_json);
    if (r.contains("covariance")) {
      const json& names = r["covariance"]["names"];
      bool same = !names.empty();
      for (const json& n : names) same = same && sameValue(r["parameters"], n.get<std::string>(), model);
      if (same) {
        const std::size_t n = names.size();
        out.covariance.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
        for (const json& nm : names) out.params.push_back(*paramNamed(nm.get<std::string>()));
        for (std::size_t a = 0; a < n; ++a)
          for (std::size_t b = 0; b < n; ++b)
            out.covariance(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) =
                r["covariance"]["matrix"][a][b].get<double>() * displayToSi(out.params[a]) * displayToSi(out.params[b]);
        out.source = "refine";
        return out;
      }
    }
  }
  // 2 x 2 blocks: (r0, delta) from the range fit, (H, H0) and (V, V0) from the FOV step.
  struct Block {
    RefineParam a, b;
    double sa, sb, rho;  // display units
  };
  std::vector<Block> blocks;
  json range = range_json.empty() ? json(nullptr) : json::parse(range_json);
  if (range.is_object() && sameValue(range["parameters"], "r0", model) && sameValue(range["parameters"], "delta", model)) {
    const json& f = range["fit"];
    blocks.push_back({RefineParam::Standoff, RefineParam::RangeUnit, f["standoff_sigma_units"].get<double>(),
                      f["range_unit_sigma_m"].get<double>(), f["correlation"].get<double>()});
  }
  json fov = !fov_json.empty() ? json::parse(fov_json) : (range.is_object() && range.contains("fov") ? range["fov"] : json(nullptr));
  if (fov.is_object()) {
    const json& p = fov["parameters"];
    if (sameValue(p, "H", model) && sameValue(p, "H0", model))
      blocks.push_back({RefineParam::HFov, RefineParam::HOffset, p["H"]["sigma"].get<double>(), p["H0"]["sigma"].get<double>(),
                        fov["h_correlation"].get<double>()});
    if (sameValue(p, "V", model) && sameValue(p, "V0", model))
      blocks.push_back({RefineParam::VFov, RefineParam::VOffset, p["V"]["sigma"].get<double>(), p["V0"]["sigma"].get<double>(),
                        fov["v_correlation"].get<double>()});
  }
  if (blocks.empty()) return out;
  const Eigen::Index n = static_cast<Eigen::Index>(2 * blocks.size());
  out.covariance = Eigen::MatrixXd::Zero(n, n);
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    const Block& b = blocks[k];
    const Eigen::Index i = static_cast<Eigen::Index>(2 * k);
    const double sa = b.sa * displayToSi(b.a), sb = b.sb * displayToSi(b.b);
    out.covariance(i, i) = sa * sa;
    out.covariance(i + 1, i + 1) = sb * sb;
    out.covariance(i, i + 1) = out.covariance(i + 1, i) = b.rho * sa * sb;
    out.params.push_back(b.a);
    out.params.push_back(b.b);
  }
  out.source = "range + fov";
  return out;
}

double pointSigma(const ScannerParams& model, const ParameterCovariance& c, double row, double col, double range_units) {
  const Eigen::Index n = static_cast<Eigen::Index>(c.params.size());
  Eigen::MatrixXd J(3, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const RefineParam p = c.params[static_cast<std::size_t>(j)];
    const double x = getParam(model, p);
    const double h = 1e-6 * std::max(std::fabs(x), unitOf(p) == "rad" ? 1.0 : std::fabs(x) > 0 ? std::fabs(x) : 1.0);
    ScannerParams a = model, b = model;
    setParam(a, p, x + h);
    setParam(b, p, x - h);
    J.col(j) = (ScannerModel(a).toPoint(row, col, range_units) - ScannerModel(b).toPoint(row, col, range_units)) / (2 * h);
  }
  return std::sqrt(std::max(0.0, (J * c.covariance * J.transpose()).trace()));
}

UncertaintyMap uncertaintyMap(const ScannerParams& model, const ParameterCovariance& c, double range_m) {
  if (c.params.empty()) throw InputError("uncertainty map: no parameter covariance (no step report gives one)");
  if (!(range_m > model.standoffDistance()) || !(range_m < model.maxPathLength()))
    throw InputError("uncertainty map: range " + std::to_string(range_m) + " m is outside the model's " +
                     std::to_string(model.standoffDistance()) + " .. " + std::to_string(model.maxPathLength()) + " m");
  UncertaintyMap u;
  u.range_m = range_m;
  u.rows = model.rows;
  u.cols = model.cols;
  u.source = c.source;
  for (RefineParam p : c.params) u.parameters.push_back(toString(p));
  const double r = range_m / model.range_unit_m - model.standoff_units;
  // One model per perturbed parameter, built once: J column j at every pixel.
  const Eigen::Index n = static_cast<Eigen::Index>(c.params.size());
  std::vector<ScannerModel> plus, minus;
  std::vector<double> step;
  for (RefineParam p : c.params) {
    const double x = getParam(model, p);
    const double h = 1e-6 * std::max(std::fabs(x), unitOf(p) == "rad" ? 1.0 : std::fabs(x) > 0 ? std::fabs(x) : 1.0);
    ScannerParams a = model, b = model;
    setParam(a, p, x + h);
    setParam(b, p, x - h);
    plus.emplace_back(a);
    minus.emplace_back(b);
    step.push_back(h);
  }
  u.sigma_m.resize(static_cast<std::size_t>(u.rows) * static_cast<std::size_t>(u.cols));
  Eigen::MatrixXd J(3, n);
  for (int row = 0; row < u.rows; ++row)
    for (int col = 0; col < u.cols; ++col) {
      for (Eigen::Index j = 0; j < n; ++j) {
        const std::size_t k = static_cast<std::size_t>(j);
        J.col(j) = (plus[k].toPoint(row, col, r) - minus[k].toPoint(row, col, r)) / (2 * step[k]);
      }
      u.sigma_m[static_cast<std::size_t>(row) * static_cast<std::size_t>(u.cols) + static_cast<std::size_t>(col)] =
          std::sqrt(std::max(0.0, (J * c.covariance * J.transpose()).trace()));
    }
  std::vector<double> sorted = u.sigma_m;
  std::sort(sorted.begin(), sorted.end());
  u.min_m = sorted.front();
  u.max_m = sorted.back();
  u.median_m = sorted[sorted.size() / 2];
  return u;
}

// ---------------------------------------------------------------------------------------------
// Quality report.

std::vector<Verdict> verdicts(const ReportInputs& in) {
  std::vector<Verdict> v;
  const ReportThresholds& th = in.thresholds;
  if (!in.planes.empty() || !in.missing_planes.empty()) {
    Verdict found{"validation planes found (of those listed by seed pixel, missing)", double(in.missing_planes.size()),
                  0.0, "planes", "<=", in.missing_planes.empty()};
    found.count = true;
    v.push_back(found);
  }
  if (!in.planes.empty()) {
    double worst = 0, sum_m = 0, sum_o = 0;
    for (const PlaneCheck& p : in.planes) {
      worst = std::max(worst, p.rms_mirror_m);
      sum_m += p.rms_mirror_m;
      sum_o += p.rms_orthogonal_m;
    }
    v.push_back({"worst plane RMS residual, calibrated mirror model", worst, th.plane_rms_m, "m", "<=",
                 worst <= th.plane_rms_m});
    const double ratio = sum_m > 0 ? sum_o / sum_m : std::numeric_limits<double>::infinity();
    v.push_back({"mean plane RMS, orthogonal / mirror model (the simple model warps planes when > 1)", ratio, 1.0, "-",
                 ">", ratio > 1.0});
  }
  if (!in.angles.empty()) {
    double worst = 0, worst_o = 0;
    for (const AngleCheck& a : in.angles) {
      worst = std::max(worst, std::fabs(a.mirror_deg - a.known_deg));
      worst_o = std::max(worst_o, std::fabs(a.orthogonal_deg - a.known_deg));
    }
    v.push_back({"worst angle error between planes, calibrated mirror model", worst, th.angle_error_deg, "deg", "<=",
                 worst <= th.angle_error_deg});
    Verdict o{"worst angle error between planes, orthogonal model (same parameters; for comparison)", worst_o,
              th.angle_error_deg, "deg", "<=", worst_o <= th.angle_error_deg};
    o.informative = true;
    v.push_back(o);
  }
  if (!in.targets.empty()) {
    double s = 0;
    for (const TargetCheck& t : in.targets) s += t.residual_px * t.residual_px;
    const double rms = std::sqrt(s / static_cast<double>(in.targets.size()));
    v.push_back({"RMS target pixel residual under the model", rms, th.target_rms_px, "px", "<=", rms <= th.target_rms_px});
  }
  if (!in.range_json.empty()) {
    const json r = json::parse(in.range_json);
    const double rms = r.at("fit").at("rms_units").get<double>();
    v.push_back({"RMS residual of the range-fit inliers", rms, th.range_rms_units, "range units", "<=",
                 rms <= th.range_rms_units});
  }
  return v;
}

std::string qualityReportJson(const ReportInputs& in) {
  json notes = json::array();
  auto parseStep = [&](const std::string& text, const char* name) -> json {
    if (text.empty()) return json(nullptr);
    try {
      return json::parse(text);
    } catch (const json::exception& e) {
      throw FormatError(std::string(name) + " report: not valid JSON: " + e.what());
    }
  };
  const json range = parseStep(in.range_json, "range"), fov = parseStep(in.fov_json, "fov"),
             refine = parseStep(in.refine_json, "refine");

  // Parameters: value from the model under test; sigma from the latest step report that
  // estimated it for this very value (refine > fov > range).
  json params = json::object(), changes = json::array();
  const std::vector<ReportParameter> now = displayParameters(in.model), start = displayParameters(in.start);
  for (std::size_t i = 0; i < now.size(); ++i) {
    const ReportParameter& p = now[i];
    json sigma = nullptr;
    std::string source;
    for (const auto& step : {std::make_pair(&refine, "refine"), std::make_pair(&fov, "fov"), std::make_pair(&range, "range")}) {
      const json& s = *step.first;
      if (s.is_null() || !s.contains("parameters") || !s["parameters"].contains(p.name)) continue;
      const json& e = s["parameters"][p.name];
      if (e["sigma"].is_null()) continue;
      const double v = e["value"].get<double>();
      if (std::fabs(v - p.value) > 1e-9 * std::max(1.0, std::fabs(p.value))) {
        notes.push_back("the " + std::string(step.second) + " report's " + p.name + " (" + std::to_string(v) +
                        ") differs from the model's; its sigma is not used");
        continue;
      }
      sigma = e["sigma"];
      source = step.second;
      break;
    }
    params[p.name] = {{"value", p.value}, {"sigma", sigma}, {"unit", p.unit}, {"sigma_from", source}};
    changes.push_back({{"name", p.name},
                       {"unit", p.unit},
                       {"start", start[i].value},
                       {"value", p.value},
                       {"change", p.value - start[i].value}});
  }

  json planes = json::array();
  for (const PlaneCheck& p : in.planes)
    planes.push_back({{"image", p.image},
                      {"id", p.id},
                      {"points", p.points},
                      {"rms_m", {{"mirror", p.rms_mirror_m}, {"orthogonal", p.rms_orthogonal_m}}},
                      {"max_m", {{"mirror", p.max_mirror_m}, {"orthogonal", p.max_orthogonal_m}}},
                      {"coefficients",
                       {{"mirror", planeJson(p.mirror_plane)}, {"orthogonal", planeJson(p.orthogonal_plane)}}},
                      {"pass", p.rms_mirror_m <= in.thresholds.plane_rms_m}});
  json angles = json::array();
  for (const AngleCheck& a : in.angles)
    angles.push_back({{"image", a.image},
                      {"a", a.a},
                      {"b", a.b},
                      {"known_deg", a.known_deg},
                      {"measured_deg", {{"mirror", a.mirror_deg}, {"orthogonal", a.orthogonal_deg}}},
                      {"error_deg", {{"mirror", std::fabs(a.mirror_deg - a.known_deg)},
                                     {"orthogonal", std::fabs(a.orthogonal_deg - a.known_deg)}}}});
  json targets = json::array();
  for (const TargetCheck& t : in.targets)
    targets.push_back({{"id", t.id},
                       {"row", t.row},
                       {"col", t.col},
                       {"row_residual_px", t.row_residual_px},
                       {"col_residual_px", t.col_residual_px},
                       {"residual_px", t.residual_px},
                       {"residual_deg", t.residual_deg},
                       {"range_residual_m", numberOrNull(t.range_residual_m)}});
  json verdict_list = json::array();
  bool all = true;
  for (const Verdict& v : verdicts(in)) {
    if (!v.informative) all = all && v.pass;
    verdict_list.push_back({{"check", v.check},
                            {"value", v.count ? json(static_cast<long long>(std::llround(v.value))) : numberOrNull(v.value)},
                            {"threshold", v.count ? json(static_cast<long long>(std::llround(v.threshold))) : json(v.threshold)},
                            {"unit", v.unit},
                            {"rule", v.rule},
                            {"pass", v.pass},
                            {"count", v.count},
                            {"informative", v.informative}});
  }
  for (const std::string& m : in.missing_planes) notes.push_back("plane not found: " + m);
  for (const std::string& n : in.notes) notes.push_back(n);

  json provenance = {{"version", in.provenance.version},
                     {"date_utc", in.provenance.date_utc},
                     {"command_line", in.provenance.command_line},
                     {"inputs", json::array()}};
  for (const ReportInputFile& f : in.provenance.inputs)
    provenance["inputs"].push_back({{"role", f.role}, {"file", f.file}, {"sha256", f.sha256}, {"bytes", f.bytes}});

  // The truth (simulated data): error = value - true, and that error in sigmas.
  json truth = nullptr;
  if (in.truth) {
    truth = {{"file", in.truth_name}, {"parameters", json::object()}};
    const std::vector<ReportParameter> tp = displayParameters(*in.truth);
    for (std::size_t i = 0; i < tp.size() && i < now.size(); ++i) {
      const json& sg = params[now[i].name]["sigma"];
      const double err = now[i].value - tp[i].value;
      truth["parameters"][now[i].name] = {{"true", tp[i].value},
                                          {"value", now[i].value},
                                          {"error", err},
                                          {"unit", now[i].unit},
                                          {"error_in_sigma", sg.is_number() && sg.get<double>() > 0
                                                                 ? json(err / sg.get<double>())
                                                                 : json(nullptr)}};
    }
  }

  json left_out = json::array();
  if (!in.targets_json.empty()) {
    try {
      const json t = json::parse(in.targets_json);
      for (const json& k : t.at("skipped")) left_out.push_back(k);
    } catch (const json::exception& e) {
      throw FormatError(std::string("targets report: not a `calibrate targets --report`: ") + e.what());
    }
  }

  json uncertainty = nullptr;
  if (in.uncertainty) {
    const UncertaintyMap& u = *in.uncertainty;
    json at = json::array();
    const int rs[] = {0, u.rows / 2, u.rows - 1}, cs[] = {0, u.cols / 2, u.cols - 1};
    for (int r : rs)
      for (int c : cs)
        at.push_back({{"row", r},
                      {"col", c},
                      {"sigma_mm", u.sigma_m[static_cast<std::size_t>(r) * static_cast<std::size_t>(u.cols) +
                                             static_cast<std::size_t>(c)] * 1e3}});
    uncertainty = {{"range_m", u.range_m},
                   {"source", u.source},
                   {"parameters", u.parameters},
                   {"min_mm", u.min_m * 1e3},
                   {"median_mm", u.median_m * 1e3},
                   {"max_mm", u.max_m * 1e3},
                   {"at", at}};
  }

  json j = {{"model", {{"file", in.model_name}, {"kind", toString(in.model.model)}, {"profile", in.model.profile}}},
            {"start_model", in.start_name},
            {"parameters", params},
            {"changes", changes},
            {"range_fit", range.is_null() ? json(nullptr) : range["fit"]},
            {"alternation", range.is_null() || !range.contains("alternation") ? json(nullptr) : range["alternation"]},
            {"refinement", refine.is_null() ? json(nullptr)
                                            : json{{"estimates", refine["estimates"]},
                                                   {"correlation", refine["correlation"]},
                                                   {"sigma0", refine["sigma0"]},
                                                   {"groups", refine.value("groups", json::array())},
                                                   {"residuals", refine.value("residuals", json(nullptr))},
                                                   {"unknowns", refine.value("unknowns", json(nullptr))},
                                                   {"converged", refine["converged"]}}},
            {"provenance", provenance},
            {"truth", truth},
            {"targets_left_out", left_out},
            {"uncertainty", uncertainty},
            {"targets", targets},
            {"planes", planes},
            {"angles", angles},
            {"verdicts", verdict_list},
            {"all_pass", all},
            {"thresholds", {{"plane_rms_m", in.thresholds.plane_rms_m},
                            {"angle_error_deg", in.thresholds.angle_error_deg},
                            {"target_rms_px", in.thresholds.target_rms_px},
                            {"range_rms_units", in.thresholds.range_rms_units}}},
            {"plots", in.plots},
            {"notes", notes}};
  return dumpJson(j) + "\n";
}

std::string qualityReportHtml(const std::string& report_json, const std::vector<ReportPlot>& plots) {
  const json j = json::parse(report_json);
  std::string h;
  h += "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>rangenav calibration report</title>\n"
       "<style>body{font-family:sans-serif;max-width:72em;margin:2em auto;color:#222}"
       "table{border-collapse:collapse;margin:0.5em 0 1.5em}td,th{border:1px solid #bbb;padding:0.2em 0.6em;"
       "text-align:right}th{background:#eee}td.l,th.l{text-align:left}.pass{color:#070;font-weight:bold}"
       ".fail{color:#b00;font-weight:bold}img{max-width:100%;border:1px solid #ccc;margin:0.3em}figure{margin:0.5em 0}"
       "figcaption{font-size:90%;color:#444}</style></head><body>\n";
  h += "<h1>Calibration quality report</h1>\n<p>Model: <code>" + esc(j["model"]["file"].get<std::string>()) + "</code> (" +
       esc(j["model"]["kind"].get<std::string>()) + "), compared with the starting model <code>" +
       esc(j["start_model"].get<std::string>()) + "</code>.</p>\n";
  if (j.contains("provenance") && j["provenance"].is_object()) {
    const json& pv = j["provenance"];
    h += "<h2>Provenance</h2>\n<p>rangenav " + esc(pv["version"].get<std::string>()) + ", " +
         esc(pv["date_utc"].get<std::string>()) + "<br>Command line: <code>" + esc(pv["command_line"].get<std::string>()) +
         "</code></p>\n<table><tr><th class=\"l\">input</th><th class=\"l\">file</th><th>bytes</th><th "
         "class=\"l\">SHA-256</th></tr>\n";
    for (const json& f : pv["inputs"])
      h += "<tr><td class=\"l\">" + esc(f["role"].get<std::string>()) + "</td><td class=\"l\"><code>" +
           esc(f["file"].get<std::string>()) + "</code></td><td>" + std::to_string(f["bytes"].get<std::uintmax_t>()) +
           "</td><td class=\"l\"><code>" + esc(f["sha256"].get<std::string>()) + "</code></td></tr>\n";
    h += "</table>\n";
  }
  auto passCell = [](bool p) { return std::string(p ? "<td class=\"pass l\">pass</td>" : "<td class=\"fail l\">FAIL</td>"); };

  h += "<h2>Verdicts</h2>\n<table><tr><th class=\"l\">check</th><th>value</th><th>rule</th><th>threshold</th><th "
       "class=\"l\">unit</th><th class=\"l\">verdict</th></tr>\n";
  for (const json& v : j["verdicts"]) {
    const bool count = v.value("count", false);
    auto cell = [&](const json& x) {
      return count && x.is_number_integer() ? std::to_string(x.get<long long>()) : fmtJ(x, 5);
    };
    const bool informative = v.value("informative", false);
    h += "<tr><td class=\"l\">" + esc(v["check"].get<std::string>()) + "</td><td>" + cell(v["value"]) + "</td><td>" +
         esc(v["rule"].get<std::string>()) + "</td><td>" + cell(v["threshold"]) + "</td><td class=\"l\">" +
         esc(v["unit"].get<std::string>()) + "</td>" +
         (informative ? std::string("<td class=\"l\">") + (v["pass"].get<bool>() ? "within" : "beyond") +
                            " (for comparison)</td>"
                      : passCell(v["pass"].get<bool>())) +
         "</tr>\n";
  }
  h += "</table>\n<p>Overall: " + std::string(j["all_pass"].get<bool>() ? "<span class=\"pass\">every check passes</span>"
                                                                       : "<span class=\"fail\">some checks fail</span>") +
       "</p>\n";

  const bool has_truth = j.contains("truth") && j["truth"].is_object();
  h += "<h2>Parameters</h2>\n";
  if (has_truth)
    h += "<p>True values from <code>" + esc(j["truth"]["file"].get<std::string>()) +
         "</code>; error = value &minus; true, and in units of the reported sigma.</p>\n";
  h += "<table><tr><th class=\"l\">parameter</th><th>value</th><th>&plusmn; sigma</th><th "
       "class=\"l\">unit</th><th>start</th><th>change</th><th class=\"l\">sigma from</th>" +
       std::string(has_truth ? "<th>true</th><th>error</th><th>error [sigma]</th>" : "") + "</tr>\n";
  for (const json& c : j["changes"]) {
    const std::string n = c["name"].get<std::string>();
    const json& p = j["parameters"][n];
    const int prec = precisionFor(n);
    h += "<tr><td class=\"l\">" + esc(n) + "</td><td>" + fmtJ(p["value"], prec) + "</td><td>" + fmtJ(p["sigma"], prec + 1) +
         "</td><td class=\"l\">" + esc(c["unit"].get<std::string>()) + "</td><td>" + fmtJ(c["start"], prec) + "</td><td>" +
         fmtJ(c["change"], prec) + "</td><td class=\"l\">" + esc(p["sigma_from"].get<std::string>()) + "</td>";
    if (has_truth) {
      const json& t = j["truth"]["parameters"][n];
      h += "<td>" + fmtJ(t["true"], prec) + "</td><td>" + fmtJ(t["error"], prec + 1) + "</td><td>" +
           fmtJ(t["error_in_sigma"], 2) + "</td>";
    }
    h += "</tr>\n";
  }
  h += "</table>\n";
  if (j["refinement"].is_object()) {
    h += "<h3>Joint refinement</h3>\n<table><tr><th class=\"l\">parameter</th><th class=\"l\">estimated</th><th "
         "class=\"l\">held fixed because</th></tr>\n";
    for (const json& e : j["refinement"]["estimates"])
      h += "<tr><td class=\"l\">" + esc(e["name"].get<std::string>()) + "</td><td class=\"l\">" +
           (e["estimated"].get<bool>() ? "yes" : "no") + "</td><td class=\"l\">" + esc(e["held_reason"].get<std::string>()) +
           "</td></tr>\n";
    h += "</table>\n<p>Correlation of the estimated parameters:</p>\n<table><tr><th></th>";
    const json& names = j["refinement"]["correlation"]["names"];
    for (const json& n : names) h += "<th>" + esc(n.get<std::string>()) + "</th>";
    h += "</tr>\n";
    for (std::size_t r = 0; r < names.size(); ++r) {
      h += "<tr><th>" + esc(names[r].get<std::string>()) + "</th>";
      for (const json& v : j["refinement"]["correlation"]["matrix"][r]) h += "<td>" + fmtJ(v, 3) + "</td>";
      h += "</tr>\n";
    }
    const json& nres = j["refinement"]["residuals"];
    const json& nunk = j["refinement"]["unknowns"];
    h += "</table>\n<h3>Observation groups: &chi;&sup2; / degrees of freedom</h3>\n<p>Unit-weight standard deviation s = " +
         fmtJ(j["refinement"]["sigma0"], 3) +
         (nres.is_number_integer() && nunk.is_number_integer()
              ? " (" + std::to_string(nres.get<long long>()) + " residuals, " + std::to_string(nunk.get<long long>()) +
                    " unknowns)"
              : std::string()) +
         ". Per group, the degrees of freedom are its redundancy (the sum of 1 &minus; h<sub>ii</sub> over "
         "its residuals, h the hat matrix); they add up to residuals &minus; unknowns, and &chi;&sup2;/dof near 1 in "
         "every group means the group's sigma is right.</p>\n<table><tr><th class=\"l\">group</th><th>residuals</th>"
         "<th>&chi;&sup2;</th><th>dof</th><th>&chi;&sup2; / dof</th><th>&radic;(&chi;&sup2; / dof)</th></tr>\n";
    for (const json& g : j["refinement"]["groups"]) {
      const json& q = g["chi2_per_dof"];
      h += "<tr><td class=\"l\">" + esc(g["name"].get<std::string>()) + "</td><td>" +
           std::to_string(g["residuals"].get<std::size_t>()) + "</td><td>" + fmtJ(g["chi2"], 1) + "</td><td>" +
           fmtJ(g["redundancy"], 1) + "</td><td>" + fmtJ(q, 3) + "</td><td>" +
           (q.is_number() ? fmt(std::sqrt(std::max(0.0, q.get<double>())), 3) : fmt(std::numeric_limits<double>::quiet_NaN(), 3)) + "</td></tr>\n";
    }
    h += "</table>\n";
  }

  if (j["range_fit"].is_object()) {
    const json& f = j["range_fit"];
    h += "<h2>Range vs distance</h2>\n<p>range = z / delta &minus; r0: r0 = " + fmtJ(f["standoff_units"], 3) + " &plusmn; " +
         fmtJ(f["standoff_sigma_units"], 3) + " range units, delta = " + fmtJ(f["range_unit_m"], 9) + " &plusmn; " +
         fmtJ(f["range_unit_sigma_m"], 9) + " m; inlier RMS " + fmtJ(f["rms_units"], 3) + " range units; LMedS scale " +
         fmtJ(f["lmeds_scale_units"], 3) + ".</p>\n<table><tr><th>distance [m]</th><th>median [units]</th><th>images</th>"
         "<th>spread [units]</th><th>residual [units]</th><th>LMedS residual [units]</th><th class=\"l\">inlier</th></tr>\n";
    for (const json& r : f["table"])
      h += "<tr><td>" + fmtJ(r["distance_m"], 4) + "</td><td>" + fmtJ(r["range_units"], 1) + "</td><td>" +
           std::to_string(r["images"].get<int>()) + "</td><td>" + fmtJ(r["spread_units"], 1) + "</td><td>" +
           fmtJ(r["residual_units"], 3) + "</td><td>" + fmtJ(r["lmeds_residual_units"], 3) + "</td>" +
           (r["inlier"].get<bool>() ? "<td class=\"l\">yes</td>" : "<td class=\"fail l\">outlier</td>") + "</tr>\n";
    h += "</table>\n";
  }
  if (j["alternation"].is_object()) {
    h += "<p>Alternation of the range and FOV steps (" +
         std::string(j["alternation"]["converged"].get<bool>() ? "converged" : "NOT converged") +
         "):</p>\n<table><tr><th>round</th><th>centre row</th><th>centre col</th><th>r0</th><th>delta [m]</th><th>H "
         "[deg]</th><th>V [deg]</th><th>H0 [deg]</th><th>V0 [deg]</th></tr>\n";
    for (const json& r : j["alternation"]["rounds"])
      h += "<tr><td>" + std::to_string(r["round"].get<int>()) + "</td><td>" + fmtJ(r["centre_row"], 2) + "</td><td>" +
           fmtJ(r["centre_col"], 2) + "</td><td>" + fmtJ(r["r0"], 3) + "</td><td>" + fmtJ(r["delta"], 9) + "</td><td>" +
           fmtJ(r["H_deg"], 4) + "</td><td>" + fmtJ(r["V_deg"], 4) + "</td><td>" + fmtJ(r["H0_deg"], 4) + "</td><td>" +
           fmtJ(r["V0_deg"], 4) + "</td></tr>\n";
    h += "</table>\n";
  }

  if (!j["targets"].empty()) {
    h += "<h2>Targets, worst first</h2>\n<table><tr><th class=\"l\">id</th><th>row</th><th>col</th><th>row res. "
         "[px]</th><th>col res. [px]</th><th>residual [px]</th><th>residual [deg]</th><th>range res. [mm]</th></tr>\n";
    for (const json& t : j["targets"]) {
      const json rr = t["range_residual_m"].is_number() ? json(t["range_residual_m"].get<double>() * 1e3) : json(nullptr);
      h += "<tr><td class=\"l\">" + esc(t["id"].get<std::string>()) + "</td><td>" + fmtJ(t["row"], 2) + "</td><td>" +
           fmtJ(t["col"], 2) + "</td><td>" + fmtJ(t["row_residual_px"], 3) + "</td><td>" + fmtJ(t["col_residual_px"], 3) +
           "</td><td>" + fmtJ(t["residual_px"], 3) + "</td><td>" + fmtJ(t["residual_deg"], 4) + "</td><td>" + fmtJ(rr, 2) +
           "</td></tr>\n";
    }
    h += "</table>\n";
  }

  if (j.contains("targets_left_out") && !j["targets_left_out"].empty()) {
    h += "<h2>Targets left out</h2>\n<p>" + std::to_string(j["targets_left_out"].size()) +
         " targets could not be located in the intensity image by <code>calibrate targets</code>:</p>\n<table><tr><th "
         "class=\"l\">id</th><th>row</th><th>col</th><th class=\"l\">reason</th></tr>\n";
    for (const json& t : j["targets_left_out"])
      h += "<tr><td class=\"l\">" + esc(t["id"].get<std::string>()) + "</td><td>" + fmtJ(t["row"], 1) + "</td><td>" +
           fmtJ(t["col"], 1) + "</td><td class=\"l\">" + esc(t["reason"].get<std::string>()) + "</td></tr>\n";
    h += "</table>\n";
  }
  if (j.contains("uncertainty") && j["uncertainty"].is_object()) {
    const json& u = j["uncertainty"];
    std::string names;
    for (const json& n : u["parameters"]) names += (names.empty() ? "" : ", ") + esc(n.get<std::string>());
    h += "<h2>Uncertainty map</h2>\n<p>1-&sigma; position error of a point measured at a beam length of " +
         fmtJ(u["range_m"], 2) + " m, propagated from the covariance of " + names + " (from the " +
         esc(u["source"].get<std::string>()) + " report): min " + fmtJ(u["min_mm"], 2) + " mm, median " +
         fmtJ(u["median_mm"], 2) + " mm, max " + fmtJ(u["max_mm"], 2) + " mm.</p>\n<table><tr><th>row</th><th>col</th>"
         "<th>&sigma; [mm]</th></tr>\n";
    for (const json& a : u["at"])
      h += "<tr><td>" + std::to_string(a["row"].get<int>()) + "</td><td>" + std::to_string(a["col"].get<int>()) +
           "</td><td>" + fmtJ(a["sigma_mm"], 3) + "</td></tr>\n";
    h += "</table>\n";
  }

  if (!j["planes"].empty()) {
    h += "<h2>Planar surfaces: calibrated mirror model vs orthogonal model</h2>\n<table><tr><th class=\"l\">image</th><th "
         "class=\"l\">plane</th><th>points</th><th>RMS mirror [mm]</th><th>RMS orthogonal [mm]</th><th>max mirror "
         "[mm]</th><th>max orthogonal [mm]</th><th class=\"l\">verdict</th></tr>\n";
    for (const json& p : j["planes"])
      h += "<tr><td class=\"l\">" + esc(p["image"].get<std::string>()) + "</td><td class=\"l\">" +
           esc(p["id"].get<std::string>()) + "</td><td>" + std::to_string(p["points"].get<std::size_t>()) + "</td><td>" +
           fmt(p["rms_m"]["mirror"].get<double>() * 1e3, 2) + "</td><td>" +
           fmt(p["rms_m"]["orthogonal"].get<double>() * 1e3, 2) + "</td><td>" +
           fmt(p["max_m"]["mirror"].get<double>() * 1e3, 2) + "</td><td>" +
           fmt(p["max_m"]["orthogonal"].get<double>() * 1e3, 2) + "</td>" + passCell(p["pass"].get<bool>()) + "</tr>\n";
    h += "</table>\n";
  }
  if (!j["angles"].empty()) {
    h += "<h2>Angles between planes (SegComp measure)</h2>\n<table><tr><th class=\"l\">image</th><th class=\"l\">a</th><th "
         "class=\"l\">b</th><th>known [deg]</th><th>mirror [deg]</th><th>orthogonal [deg]</th><th>error mirror "
         "[deg]</th><th>error orthogonal [deg]</th></tr>\n";
    for (const json& a : j["angles"])
      h += "<tr><td class=\"l\">" + esc(a["image"].get<std::string>()) + "</td><td class=\"l\">" +
           esc(a["a"].get<std::string>()) + "</td><td class=\"l\">" + esc(a["b"].get<std::string>()) + "</td><td>" +
           fmtJ(a["known_deg"], 2) + "</td><td>" + fmtJ(a["measured_deg"]["mirror"], 3) + "</td><td>" +
           fmtJ(a["measured_deg"]["orthogonal"], 3) + "</td><td>" + fmtJ(a["error_deg"]["mirror"], 3) + "</td><td>" +
           fmtJ(a["error_deg"]["orthogonal"], 3) + "</td></tr>\n";
    h += "</table>\n";
  }
  if (!plots.empty()) {
    h += "<h2>Plots</h2>\n";
    for (const ReportPlot& p : plots)
      h += "<figure><img src=\"data:image/png;base64," + base64Encode(p.png) + "\" alt=\"" + esc(p.name) +
           "\"><figcaption>" + esc(p.caption) + " (" + esc(p.name) + ")</figcaption></figure>\n";
  } else if (!j["plots"].empty()) {
    h += "<h2>Plots</h2>\n";
    for (const json& p : j["plots"]) h += "<img src=\"" + esc(p.get<std::string>()) + "\" alt=\"" + esc(p.get<std::string>()) + "\">\n";
  }
  if (!j["notes"].empty()) {
    h += "<h2>Notes</h2>\n<ul>\n";
    for (const json& n : j["notes"]) h += "<li>" + esc(n.get<std::string>()) + "</li>\n";
    h += "</ul>\n";
  }
  h += "</body></html>\n";
  return h;
}

}  // namespace rangenav
