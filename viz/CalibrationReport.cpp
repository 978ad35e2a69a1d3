// The quality report of a calibrated model: checks, plots and the self-contained HTML page.
#include "viz/CalibrationReport.hpp"

#include <nlohmann/json.hpp>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <map>

#include "camera/ConversionTable.hpp"
#include "calibration/Manifest.hpp"
#include "camera/ModelConfig.hpp"
#include "core/Paths.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "filters/PlaneExtraction.hpp"
#include "viz/Charts.hpp"

namespace rangenav::viz {

namespace {

std::string utcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

/// Symmetric colour range covering the finite values of both lists.
std::pair<double, double> commonRange(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0.0;
  for (const auto* v : {&a, &b})
    for (double x : *v)
      if (std::isfinite(x)) m = std::max(m, std::fabs(x));
  if (!(m > 0)) m = 1.0;
  return {-m, m};
}

}  // namespace

std::vector<ReportPlot> reportPlots(const ReportInputs& in, const std::string& refine_json, const StageFile& stage) {
  std::vector<ReportPlot> plots;
  // Renders through `draw` into the staged file and keeps its bytes for the HTML page.
  auto add = [&](const std::string& name, const std::string& caption, const std::function<void(const std::string&)>& draw) {
    const std::string path = stage(name);
    draw(path);
    plots.push_back({name, caption, readFile(path)});
  };
  const int rows = in.model.rows, cols = in.model.cols;

  if (!in.range_json.empty()) {
    const nlohmann::json r = nlohmann::json::parse(in.range_json);
    const nlohmann::json& f = r.at("fit");
    Series inl{"inlier distances", {}, {}, true}, outl{"outliers (LMedS)", {}, {}, true}, line{"fit", {}, {}, false},
        res{"residual", {}, {}, true};
    double zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
    for (const nlohmann::json& t : f.at("table")) {
      const double z = t.at("distance_m").get<double>(), u = t.at("range_units").get<double>();
      Series& dst = t.at("inlier").get<bool>() ? inl : outl;
      dst.x.push_back(z);
      dst.y.push_back(u);
      res.x.push_back(z);
      res.y.push_back(t.at("residual_units").get<double>());
      zmin = std::min(zmin, z);
      zmax = std::max(zmax, z);
    }
    const double delta = f.at("range_unit_m").get<double>(), r0 = f.at("standoff_units").get<double>();
    line.x = {zmin, zmax};
    line.y = {zmin / delta - r0, zmax / delta - r0};
    ChartSpec c;
    c.title = "Range vs distance at the centre-FOV pixel";
    c.x_label = "plane distance z [m]";
    c.y_label = "range [range units]";
    c.series = {line, inl};
    if (!outl.x.empty()) c.series.push_back(outl);
    add("range_fit.png", "Range step: the centre medians against the measured distances and the fitted line",
        [&](const std::string& p) { plotChart(c, p); });
    ChartSpec rc;
    rc.title = "Range-fit residuals (outliers included)";
    rc.x_label = "plane distance z [m]";
    rc.y_label = "residual [range units]";
    rc.series = {res};
    add("range_residuals.png", "Range step: residuals of every distance", [&](const std::string& p) { plotChart(rc, p); });
  }

  if (!in.targets.empty()) {
    Series s{"target residual", {}, {}, true};
    for (std::size_t i = 0; i < in.targets.size(); ++i) {
      s.x.push_back(static_cast<double>(i + 1));
      s.y.push_back(in.targets[i].residual_px);
    }
    ChartSpec c;
    c.title = "Target residuals under the model, worst first";
    c.x_label = "rank";
    c.y_label = "residual [px]";
    c.series = {s};
    add("targets.png", "Target pixel residuals, worst first", [&](const std::string& p) { plotChart(c, p); });

    // Residual vectors (predicted - observed) over the image, scaled so that the largest is 1/8
    // of the image width.
    double worst = 0;
    for (const TargetCheck& t : in.targets) worst = std::max(worst, t.residual_px);
    const double scale = worst > 0 ? std::max(rows, cols) / 8.0 / worst : 1.0;
    Series at{"observed target", {}, {}, true}, vec{"residual x " + std::to_string(static_cast<long>(std::lround(scale))), {}, {}, false};
    vec.segments = true;
    for (const TargetCheck& t : in.targets) {
      at.x.push_back(t.col);
      at.y.push_back(t.row);
      vec.x.insert(vec.x.end(), {t.col, t.col + scale * t.col_residual_px});
      vec.y.insert(vec.y.end(), {t.row, t.row + scale * t.row_residual_px});
    }
    ChartSpec v;
    v.title = "Target residual vectors over the image (predicted - observed)";
    v.x_label = "column [px]";
    v.y_label = "row [px]";
    v.series = {at, vec};
    v.x_min = 0;
    v.x_max = cols - 1;
    v.y_min = 0;
    v.y_max = rows - 1;
    v.y_down = true;
    v.height = static_cast<int>(std::clamp(900.0 * rows / std::max(1, cols), 400.0, 1000.0));
    add("target_vectors.png", "Target residual vectors drawn over the image, magnified " + std::to_string(std::lround(scale)) +
                                  " times", [&](const std::string& p) { plotChart(v, p); });
  }

  // Coverage: the sampled plane pixels of the refinement and the targets, in image coordinates.
  {
    Series planes{"plane pixels sampled (refine)", {}, {}, true}, targets{"targets", {}, {}, true};
    planes.marker_size = 2.0;
    if (!refine_json.empty()) {
      const nlohmann::json r = nlohmann::json::parse(refine_json);
      for (const nlohmann::json& p : r.value("planes", nlohmann::json::array()))
        for (const nlohmann::json& i : p.value("samples", nlohmann::json::array())) {
          const std::size_t k = i.get<std::size_t>();
          planes.x.push_back(static_cast<double>(k % static_cast<std::size_t>(cols)));
          planes.y.push_back(static_cast<double>(k / static_cast<std::size_t>(cols)));
        }
    }
    for (const TargetCheck& t : in.targets) {
      targets.x.push_back(t.col);
      targets.y.push_back(t.row);
    }
    if (!planes.x.empty() || !targets.x.empty()) {
      ChartSpec c;
      c.title = "Coverage of the field of view by the calibration data";
      c.x_label = "column [px]";
      c.y_label = "row [px]";
      if (!planes.x.empty()) c.series.push_back(planes);
      if (!targets.x.empty()) c.series.push_back(targets);
      c.x_min = 0;
      c.x_max = cols - 1;
      c.y_min = 0;
      c.y_max = rows - 1;
      c.y_down = true;
      c.height = static_cast<int>(std::clamp(900.0 * rows / std::max(1, cols), 400.0, 1000.0));
      add("coverage.png", "Where the targets and the plane pixels of the refinement sampled the image",
          [&](const std::string& p) { plotChart(c, p); });
    }
  }

  if (!in.planes.empty()) {
    std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> maps;
    std::vector<double> all_m, all_o;
    Series vs_range{"mirror model", {}, {}, true}, vs_inc{"mirror model", {}, {}, true};
    Series vs_range_o{"orthogonal model", {}, {}, true}, vs_inc_o{"orthogonal model", {}, {}, true};
    for (Series* s : {&vs_range, &vs_inc, &vs_range_o, &vs_inc_o}) s->marker_size = 2.0;
    for (const PlaneCheck& p : in.planes) {
      auto& m = maps[p.image];
      if (m.first.empty()) {
        m.first.assign(static_cast<std::size_t>(rows) * cols, std::numeric_limits<double>::quiet_NaN());
        m.second = m.first;
      }
      // Every 4th point in the scatter plots: the shape, not ten thousand markers.
      for (std::size_t k = 0; k < p.indices.size(); ++k) {
        const double rm = p.residuals_mirror_m[k] * 1e3, ro = p.residuals_orthogonal_m[k] * 1e3;
        m.first[p.indices[k]] = rm;
        m.second[p.indices[k]] = ro;
        all_m.push_back(rm);
        all_o.push_back(ro);
        if (k % 4 != 0) continue;
        vs_range.x.push_back(p.range_m[k]);
        vs_range.y.push_back(rm);
        vs_range_o.x.push_back(p.range_m[k]);
        vs_range_o.y.push_back(ro);
        vs_inc.x.push_back(p.incidence_deg[k]);
        vs_inc.y.push_back(rm);
        vs_inc_o.x.push_back(p.incidence_deg[k]);
        vs_inc_o.y.push_back(ro);
      }
    }
    const auto range = commonRange(all_m, all_o);  // one colour scale for both models
    for (const auto& m : maps) {
      const std::string stem = m.first.substr(0, m.first.find_last_of('.'));
      add(stem + "_residuals_mirror.png", "Plane residuals of " + m.first + ", calibrated mirror model (same colour scale as the orthogonal map)",
          [&](const std::string& p) {
            plotImageMap(m.second.first, rows, cols, range.first, range.second,
                         "Plane residuals, calibrated mirror model: " + m.first, "residual [mm]", p);
          });
      add(stem + "_residuals_orthogonal.png", "Plane residuals of " + m.first + ", orthogonal model (same colour scale)",
          [&](const std::string& p) {
            plotImageMap(m.second.second, rows, cols, range.first, range.second,
                         "Plane residuals, orthogonal model: " + m.first, "residual [mm]", p);
          });
    }
    add("plane_residuals_mirror.png", "Histogram of the plane residuals, calibrated mirror model",
        [&](const std::string& p) { plotHistogram("Plane residuals, calibrated mirror model", "residual [mm]", all_m, 80, p); });
    add("plane_residuals_orthogonal.png", "Histogram of the plane residuals, orthogonal model",
        [&](const std::string& p) { plotHistogram("Plane residuals, orthogonal model", "residual [mm]", all_o, 80, p); });
    ChartSpec cr;
    cr.title = "Plane residuals against range";
    cr.x_label = "range (distance from the scanner) [m]";
    cr.y_label = "residual [mm]";
    cr.series = {vs_range_o, vs_range};
    add("plane_residuals_vs_range.png", "Plane residuals against range (every 4th point)",
        [&](const std::string& p) { plotChart(cr, p); });
    ChartSpec ci;
    ci.title = "Plane residuals against incidence angle";
    ci.x_label = "incidence angle (line of sight to plane normal) [deg]";
    ci.y_label = "residual [mm]";
    ci.series = {vs_inc_o, vs_inc};
    add("plane_residuals_vs_incidence.png", "Plane residuals against incidence angle (every 4th point)",
        [&](const std::string& p) { plotChart(ci, p); });
  }

  if (in.uncertainty) {
    const UncertaintyMap& u = *in.uncertainty;
    std::vector<double> mm(u.sigma_m);
    for (double& v : mm) v *= 1e3;
    char title[160];
    std::snprintf(title, sizeof title, "1-sigma position error at %.2f m (%s covariance)", u.range_m, u.source.c_str());
    add("uncertainty.png", std::string(title) + ": the parameter covariance propagated to a point",
        [&](const std::string& p) { plotImageMap(mm, u.rows, u.cols, title, "sigma [mm]", p); });
  }
  return plots;
}

CalibrationReport makeCalibrationReport(const CalibrationReportOptions& o, const ManifestImageReader& read,
                                        const StageFile& stage) {
  CalibrationReport rep;
  ReportInputs& in = rep.inputs;
  in.model_name = o.model;
  in.model = loadModel(o.model);
  const ValidationManifest v = loadValidationManifest(o.validation);
  in.thresholds = v.thresholds;
  in.start_name = !v.start_model.empty() ? v.start_model : (in.model.profile.empty() ? o.model : in.model.profile);
  in.start = loadModel(in.start_name);
  in.provenance.version = o.version;
  in.provenance.command_line = o.command_line;
  in.provenance.date_utc = utcNow();
  auto input = [&](const std::string& role, const std::string& file) {
    if (!isProfileName(file)) in.provenance.inputs.push_back(describeInputFile(role, file));
  };
  input("model", o.model);
  input("validation manifest", o.validation);
  if (!isProfileName(in.start_name)) input("starting model", in.start_name);
  if (!o.truth.empty()) {
    in.truth = loadModel(o.truth);
    in.truth_name = o.truth;
    input("true model", o.truth);
  }
  auto stepReport = [&](const std::string& file, const std::string& role) -> std::string {
    if (file.empty()) return "";
    input(role, file);
    return readFile(file);
  };
  in.range_json = stepReport(v.range_report, "range report");
  in.fov_json = stepReport(v.fov_report, "fov report");
  in.refine_json = stepReport(v.refine_report, "refine report");
  // The targets report exists only when `calibrate targets --report` ran: its absence is a note.
  if (!v.targets_report.empty() && ::access(v.targets_report.c_str(), F_OK) != 0)
    in.notes.push_back("no targets report " + v.targets_report +
                       " (written by `calibrate targets --report`): the targets left out are not listed");
  else
    in.targets_json = stepReport(v.targets_report, "targets report");
  if (!v.targets.empty()) {
    input("targets", v.targets);
    TargetsCsv t = loadTargetsCsv(v.targets);
    checkTargetsInImage(t, in.model);
    try {
      in.targets = checkTargets(t.targets, in.model);
    } catch (const DegenerateError& e) {
      throw DegenerateError(v.targets + ": degenerate data: " + e.what());
    }
  }

  // Validation planes: extracted under the calibrated mirror model, checked under both models.
  ScannerParams mp = in.model;
  mp.model = ModelKind::Mirror;
  const ConversionTable lut{ScannerModel(mp)};
  for (const ValidationImage& vi : v.images) {
    input("validation image", vi.file);
    const RangeImage img = read(vi.file, vi.place, in.model);
    const std::string name = baseName(vi.file);
    PlaneExtractionOptions po;
    po.distance_threshold_m = v.distance_threshold_m;
    po.min_points = static_cast<std::size_t>(v.min_points);
    po.max_planes = 40;
    const std::vector<ExtractedPlane> found = extractPlanes(lut.convert(img), po);
    std::vector<int> owner(img.size(), -1);
    for (std::size_t k = 0; k < found.size(); ++k)
      for (std::size_t i : found[k].indices) owner[i] = static_cast<int>(k);
    std::map<std::string, std::size_t> check_of;
    auto addPlane = [&](const std::string& id, std::size_t k) {
      check_of[id] = in.planes.size();
      in.planes.push_back(checkPlane(img, found[k].indices, in.model, name, id));
    };
    if (vi.auto_planes) {
      for (std::size_t k = 0; k < found.size(); ++k) addPlane("p" + std::to_string(k), k);
    } else {
      for (const ValidationPlane& p : vi.planes) {
        if (p.row >= img.rows || p.col >= img.cols)
          throw InputError(p.place + ": seed pixel (" + std::to_string(p.row) + ", " + std::to_string(p.col) +
                           ") is outside the " + std::to_string(img.rows) + "x" + std::to_string(img.cols) + " image");
        const int k = owner[img.index(p.row, p.col)];
        if (k < 0) {
          in.missing_planes.push_back(name + ": " + p.id);
          continue;
        }
        addPlane(p.id, static_cast<std::size_t>(k));
      }
    }
    for (const ValidationAngle& a : vi.angles) {
      const auto ia = check_of.find(a.a), ib = check_of.find(a.b);
      if (ia == check_of.end() || ib == check_of.end()) continue;
      in.angles.push_back(checkAngle(in.planes[ia->second], in.planes[ib->second], a.known_deg));
    }
  }

  // Uncertainty map from the latest step covariance.
  const ParameterCovariance cov = covarianceFromReports(in.range_json, in.fov_json, in.refine_json, in.model);
  if (!cov.params.empty()) {
    const double r = std::isfinite(o.uncertainty_range_m)
                         ? o.uncertainty_range_m
                         : 0.5 * (in.model.standoffDistance() + in.model.maxPathLength());
    in.uncertainty = uncertaintyMap(in.model, cov, r);
  }

  rep.plots = reportPlots(in, in.refine_json, stage);
  for (const ReportPlot& p : rep.plots) in.plots.push_back(p.name);
  rep.verdicts = verdicts(in);
  rep.json = qualityReportJson(in);
  rep.html = qualityReportHtml(rep.json, rep.plots);
  return rep;
}

}  // namespace rangenav::viz
