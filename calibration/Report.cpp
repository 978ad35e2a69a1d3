#include "calibration/Report.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "core/Error.hpp"
#include "core/Json.hpp"

namespace rangenav {

using nlohmann::json;

namespace {

json numberOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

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
                       {"centre_median_units", range.samples[i].range_units}});
  json j = {{"step", "range"},
            {"parameters", parametersObject(final_params, sig)},
            {"centre_pixel", {{"row", range.centre_row}, {"col", range.centre_col}}},
            {"most_consistent_median", "median of the images' 7x7 centre medians at each distance"},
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
                        {"H_deg", rad2deg(r.h_fov)},
                        {"V_deg", rad2deg(r.v_fov)},
                        {"H0_deg", rad2deg(r.h_offset)},
                        {"V0_deg", rad2deg(r.v_offset)},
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
  json planes = json::array();
  for (const RefinedPlane& p : r.planes)
    planes.push_back({{"image", p.name}, {"points", p.points}, {"rms_m", p.rms_m}});
  json j = {{"step", "refine"},
            {"parameters", parametersObject(r.params, sig)},
            {"estimates", params},
            {"correlation", {{"names", names}, {"matrix", corr}}},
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
// Quality report.

std::vector<Verdict> verdicts(const ReportInputs& in) {
  std::vector<Verdict> v;
  const ReportThresholds& th = in.thresholds;
  if (!in.planes.empty() || !in.missing_planes.empty()) {
    Verdict found{"validation planes found (of those listed by seed pixel, missing)", double(in.missing_planes.size()),
                  0.0, "planes", "<=", in.missing_planes.empty()};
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
    double worst = 0;
    for (const AngleCheck& a : in.angles) worst = std::max(worst, std::fabs(a.mirror_deg - a.known_deg));
    v.push_back({"worst angle error between planes, calibrated mirror model", worst, th.angle_error_deg, "deg", "<=",
                 worst <= th.angle_error_deg});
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
    all = all && v.pass;
    verdict_list.push_back({{"check", v.check},
                            {"value", numberOrNull(v.value)},
                            {"threshold", v.threshold},
                            {"unit", v.unit},
                            {"rule", v.rule},
                            {"pass", v.pass}});
  }
  for (const std::string& m : in.missing_planes) notes.push_back("plane not found: " + m);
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
                                                   {"converged", refine["converged"]}}},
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

std::string qualityReportHtml(const std::string& report_json) {
  const json j = json::parse(report_json);
  std::string h;
  h += "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>rangenav calibration report</title>\n"
       "<style>body{font-family:sans-serif;max-width:72em;margin:2em auto;color:#222}"
       "table{border-collapse:collapse;margin:0.5em 0 1.5em}td,th{border:1px solid #bbb;padding:0.2em 0.6em;"
       "text-align:right}th{background:#eee}td.l,th.l{text-align:left}.pass{color:#070;font-weight:bold}"
       ".fail{color:#b00;font-weight:bold}img{max-width:100%;border:1px solid #ccc;margin:0.3em}</style></head><body>\n";
  h += "<h1>Calibration quality report</h1>\n<p>Model: <code>" + esc(j["model"]["file"].get<std::string>()) + "</code> (" +
       esc(j["model"]["kind"].get<std::string>()) + "), compared with the starting model <code>" +
       esc(j["start_model"].get<std::string>()) + "</code>.</p>\n";
  auto passCell = [](bool p) { return std::string(p ? "<td class=\"pass l\">pass</td>" : "<td class=\"fail l\">FAIL</td>"); };

  h += "<h2>Verdicts</h2>\n<table><tr><th class=\"l\">check</th><th>value</th><th>rule</th><th>threshold</th><th "
       "class=\"l\">unit</th><th class=\"l\">verdict</th></tr>\n";
  for (const json& v : j["verdicts"])
    h += "<tr><td class=\"l\">" + esc(v["check"].get<std::string>()) + "</td><td>" + fmtJ(v["value"], 5) + "</td><td>" +
         esc(v["rule"].get<std::string>()) + "</td><td>" + fmtJ(v["threshold"], 5) + "</td><td class=\"l\">" +
         esc(v["unit"].get<std::string>()) + "</td>" + passCell(v["pass"].get<bool>()) + "</tr>\n";
  h += "</table>\n<p>Overall: " + std::string(j["all_pass"].get<bool>() ? "<span class=\"pass\">every check passes</span>"
                                                                       : "<span class=\"fail\">some checks fail</span>") +
       "</p>\n";

  h += "<h2>Parameters</h2>\n<table><tr><th class=\"l\">parameter</th><th>value</th><th>&plusmn; sigma</th><th "
       "class=\"l\">unit</th><th>start</th><th>change</th><th class=\"l\">sigma from</th></tr>\n";
  for (const json& c : j["changes"]) {
    const std::string n = c["name"].get<std::string>();
    const json& p = j["parameters"][n];
    const int prec = precisionFor(n);
    h += "<tr><td class=\"l\">" + esc(n) + "</td><td>" + fmtJ(p["value"], prec) + "</td><td>" + fmtJ(p["sigma"], prec + 1) +
         "</td><td class=\"l\">" + esc(c["unit"].get<std::string>()) + "</td><td>" + fmtJ(c["start"], prec) + "</td><td>" +
         fmtJ(c["change"], prec) + "</td><td class=\"l\">" + esc(p["sigma_from"].get<std::string>()) + "</td></tr>\n";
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
    h += "</table>\n<p>Unit-weight standard deviation s = " + fmtJ(j["refinement"]["sigma0"], 3) + ".</p>\n";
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
  if (!j["plots"].empty()) {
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
