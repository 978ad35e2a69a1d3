// calibrate range | fov | refine, simulate-calibration and report: calibrating a Perceptron 5000
// from plane images and surveyed targets (paper §2.3), the synthetic data set to try it on, and
// the quality report. The algorithms live in calibration/; this file reads and writes files.
#include <nlohmann/json.hpp>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <map>
#include <random>
#include <sstream>

#include "apps/Commands.hpp"
#include "apps/Console.hpp"
#include "apps/GeneratedVersion.hpp"
#include "calibration/CalibrationSteps.hpp"
#include "calibration/FovCalibration.hpp"
#include "calibration/Manifest.hpp"
#include "calibration/RangeCalibration.hpp"
#include "calibration/Refinement.hpp"
#include "calibration/Report.hpp"
#include "camera/ConversionTable.hpp"
#include "camera/ModelConfig.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Paths.hpp"
#include "io/RangeIO.hpp"
#include "calibration/CalibrationDataSet.hpp"
#include "viz/CalibrationReport.hpp"

namespace rangenav::cli {

namespace {

/// Reads a range image named at `place` and checks that it matches the model's image size (the
/// ManifestImageReader of the calibration steps and the report).
RangeImage readImageFor(const std::string& file, const std::string& place, const ScannerParams& model) {
  RangeImage img;
  try {
    img = readRangeImage(file);
  } catch (const InputError& e) {
    throw InputError(place + ": " + e.what());
  }
  checkImageSize(img.rows, img.cols, model, place + ": " + file + ": image");
  return img;
}

/// The parameters of `p` that have a sigma, in display units: [{name, value, sigma, unit}].
ResultJson parametersJson(const ScannerParams& p, const std::map<std::string, double>& sigma) {
  ResultJson a = ResultJson::array();
  for (const ReportParameter& d : displayParameters(p)) {
    const auto it = sigma.find(d.name);
    if (it == sigma.end()) continue;
    a.push_back({{"name", d.name}, {"value", numOrNull(d.value)}, {"sigma", numOrNull(it->second)}, {"unit", d.unit}});
  }
  return a;
}

std::string parametersText(const ResultJson& a) {
  std::string t;
  for (const ResultJson& d : a)
    t += strf("  %-6s %14.8g +- %-12.4g %s\n", d["name"].get<std::string>().c_str(), num(d["value"]), num(d["sigma"]),
              d["unit"].get<std::string>().c_str());
  return t;
}

/// "  -> A, B" for the outputs of a step.
std::string outputsText(const ResultJson& outputs) {
  std::string t = "  ->";
  for (std::size_t i = 0; i < outputs.size(); ++i) t += (i ? ", " : " ") + outputs[i].get<std::string>();
  return t + "\n";
}

ResultJson stepOutputsJson(const std::string& out, const std::string& report) {
  ResultJson a = {out};
  if (!report.empty()) a.push_back(report);
  return a;
}

/// -o/--output (the model YAML) and --report (the step's JSON report), shared by every step.
void addStepOutputOptions(CLI::App& c, std::string& out, std::string& report, const std::string& report_help) {
  c.add_option("-o,--out,--output", out, "Output model YAML")->required();
  c.add_option("--report", report, "Also write the step report (JSON): " + report_help);
}

/// Writes a step's model and, when asked, its report; both or neither (staged, then renamed).
template <typename ReportJson>
void writeStepOutputs(const ScannerParams& p, const std::string& out, const std::string& report, ReportJson json) {
  StagedOutputs outs;
  saveModelFile(p, outs.stage(out));
  if (!report.empty()) writeFileAtomically(outs.stage(report), json());
  outs.commit();
}

// ---------------------------------------------------------------------------------------------
// calibrate range

void addRange(CLI::App& parent) {
  struct Opts {
    std::string manifest, out, report;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = parent.add_subcommand(
      "range", "Standoff r0 and range unit delta from plane images at measured distances (paper 2.3.1); with a "
               "targets CSV in the manifest, alternates with the FOV step until both agree");
  c->add_option("--manifest", o->manifest, "Calibration manifest YAML (model, images: [{file, z_m}], targets)")->required();
  addStepOutputOptions(*c, o->out, o->report, "table, residuals, rounds");
  c->callback([o]() {
    const RangeStepResult r = runRangeStep(loadCalibrationManifest(o->manifest), readImageFor);
    writeStepOutputs(r.params, o->out, o->report, [&] { return r.report_json; });
    ResultJson j;
    j["images"] = r.images;
    j["distances"] = r.distances;
    j["targets"] = r.targets;
    const RangeCalibrationResult& fit = r.alternation ? r.alternation->range : r.range;
    j["range_fit"] = {{"centre_row", fit.centre_row},     {"centre_col", fit.centre_col},
                      {"inliers", fit.fit.inliers},        {"distances", fit.fit.table.size()},
                      {"rms_units", numOrNull(fit.fit.rms_units)}};
    if (r.alternation) {
      const AlternatingResult& a = *r.alternation;
      ResultJson alt;
      alt["converged"] = a.converged;
      alt["rounds"] = ResultJson::array();
      for (const AlternatingRound& k : a.rounds)
        alt["rounds"].push_back({{"round", k.round},
                                 {"centre_row", k.centre_row},
                                 {"centre_col", k.centre_col},
                                 {"standoff_units", k.standoff_units},
                                 {"range_unit_m", k.range_unit_m},
                                 {"h_offset_deg", rad2deg(k.h_offset_rad)},
                                 {"v_offset_deg", rad2deg(k.v_offset_rad)}});
      alt["fov_rms_px"] = numOrNull(a.fov.rms_px);
      j["alternation"] = alt;
    } else {
      j["alternation"] = nullptr;
    }
    j["parameters"] = parametersJson(r.params, r.sigmas);
    j["outputs"] = stepOutputsJson(o->out, o->report);
    printResult(j, [](const ResultJson& j) {
      std::string t;
      const ResultJson& f = j["range_fit"];
      if (!j["alternation"].is_null()) {
        const ResultJson& a = j["alternation"];
        t += strf("calibrate range: %zu images at %zu distances and %zu targets; range and FOV steps alternated for %zu "
                  "rounds (%s)\n",
                  j["images"].get<std::size_t>(), j["distances"].get<std::size_t>(), j["targets"].get<std::size_t>(),
                  a["rounds"].size(), a["converged"].get<bool>() ? "converged" : "NOT converged");
        for (const ResultJson& k : a["rounds"])
          t += strf("  round %d: centre pixel (%.2f, %.2f)  r0 %.4f  delta %.9f  H0 %.5f deg  V0 %.5f deg\n",
                    k["round"].get<int>(), num(k["centre_row"]), num(k["centre_col"]), num(k["standoff_units"]),
                    num(k["range_unit_m"]), num(k["h_offset_deg"]), num(k["v_offset_deg"]));
        t += strf("  %d of %zu distances inliers, RMS %.3f range units; FOV RMS %.3f px\n", f["inliers"].get<int>(),
                  f["distances"].get<std::size_t>(), num(f["rms_units"]), num(a["fov_rms_px"]));
      } else {
        t += strf("calibrate range: %zu images at %zu distances, centre-FOV pixel (%.2f, %.2f); %d inlier distances, RMS "
                  "%.3f range units\n",
                  j["images"].get<std::size_t>(), j["distances"].get<std::size_t>(), num(f["centre_row"]),
                  num(f["centre_col"]), f["inliers"].get<int>(), num(f["rms_units"]));
      }
      return t + parametersText(j["parameters"]) + outputsText(j["outputs"]);
    });
  });
}

// ---------------------------------------------------------------------------------------------
// calibrate fov

void addFov(CLI::App& parent) {
  struct Opts {
    std::string model, targets, out, report;
    bool once = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = parent.add_subcommand("fov", "Field of view H, V, H0, V0 from surveyed targets (paper 2.3.2)");
  c->add_option("--model", o->model, "Model YAML file or profile (its r0, delta, h1, h2, ... are used)")->required();
  c->add_option("--targets", o->targets, "Targets CSV: id,x_m,y_m,z_m,row,col[,range_units]")->required();
  addStepOutputOptions(*c, o->out, o->report, "sigmas, residuals worst first");
  c->add_flag("--once", o->once, "Compute the exact angles once, as the paper does (default: iterate to convergence)");
  c->callback([o]() {
    FovOptions fo;
    fo.iterate = !o->once;
    const FovStepResult st = runFovStep(o->targets, loadModel(o->model), fo);
    const FovResult& f = st.fov;
    writeStepOutputs(f.params, o->out, o->report, [&] { return fovReportJson(f); });
    ResultJson j;
    j["targets"] = st.targets;
    j["rms_px"] = numOrNull(f.rms_px);
    j["rms_alpha_deg"] = numOrNull(f.rms_alpha_deg);
    j["rms_beta_deg"] = numOrNull(f.rms_beta_deg);
    j["parameters"] = parametersJson(f.params, {{"H", rad2deg(f.h_fov_sigma)}, {"V", rad2deg(f.v_fov_sigma)},
                                                {"H0", rad2deg(f.h_offset_sigma)}, {"V0", rad2deg(f.v_offset_sigma)}});
    j["worst_targets"] = ResultJson::array();
    for (std::size_t i = 0; i < std::min<std::size_t>(3, f.residuals.size()); ++i)
      j["worst_targets"].push_back({{"id", f.residuals[i].id},
                                    {"residual_px", numOrNull(f.residuals[i].residual_px)},
                                    {"residual_deg", numOrNull(f.residuals[i].residual_deg)}});
    j["outputs"] = stepOutputsJson(o->out, o->report);
    printResult(j, [](const ResultJson& j) {
      std::string t = strf("calibrate fov: %zu targets, RMS %.3f px (alpha %.4f deg, beta %.4f deg)\n",
                           j["targets"].get<std::size_t>(), num(j["rms_px"]), num(j["rms_alpha_deg"]),
                           num(j["rms_beta_deg"]));
      t += parametersText(j["parameters"]) + "  worst targets:";
      for (const ResultJson& w : j["worst_targets"])
        t += strf(" %s %.3f px (%.4f deg)", w["id"].get<std::string>().c_str(), num(w["residual_px"]), num(w["residual_deg"]));
      return t + "\n" + outputsText(j["outputs"]);
    });
  });
}

// ---------------------------------------------------------------------------------------------
// calibrate refine

void addRefine(CLI::App& parent) {
  struct Opts {
    std::string manifest, out, report;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = parent.add_subcommand(
      "refine", "Joint nonlinear refinement of every identifiable parameter from all observations (targets with "
                "ranges, plane images), started from the closed-form results");
  c->add_option("--manifest", o->manifest, "Calibration manifest YAML (model: the closed-form result, images, targets)")->required();
  addStepOutputOptions(*c, o->out, o->report, "sigmas, correlation matrix, held parameters");
  c->callback([o]() {
    const RefineStepResult st =
        runRefineStep(loadCalibrationManifest(o->manifest), readImageFor, progressPrinter("calibrate refine"));
    const RefineResult& r = st.refine;
    writeStepOutputs(r.params, o->out, o->report, [&] { return st.report_json; });
    ResultJson j;
    j["targets"] = st.targets;
    j["plane_images"] = st.planes;
    j["residuals"] = r.residuals;
    j["unknowns"] = r.unknowns;
    j["converged"] = r.converged;
    j["solves"] = r.solves;
    j["status"] = r.status;
    j["distances_used"] = st.distances_used;
    j["distances_given"] = st.distances_given;
    j["range_report"] = st.range_report;
    j["sigma0"] = numOrNull(r.sigma0);
    j["rms_target_px"] = numOrNull(r.rms_pixel_px);
    j["rms_target_range_m"] = numOrNull(r.rms_target_range_m);
    j["rms_plane_m"] = numOrNull(r.rms_plane_m);
    j["parameters"] = ResultJson::array();
    for (const RefinedParameter& p : r.parameters) {
      const bool deg = p.unit == "rad";  // shown in degrees
      const double k = deg ? 180.0 / kPi : 1.0;
      ResultJson pj = {{"name", p.name}, {"value", numOrNull(p.value * k)}, {"unit", deg ? "deg" : p.unit},
                       {"estimated", p.estimated}};
      if (p.estimated) pj["sigma"] = numOrNull(p.sigma * k);
      else pj["held_reason"] = p.held_reason;
      j["parameters"].push_back(pj);
    }
    ResultJson names = ResultJson::array(), matrix = ResultJson::array();
    for (RefineParam e : r.estimated) names.push_back(toString(e));
    for (Eigen::Index i = 0; i < r.correlation.rows(); ++i) {
      ResultJson row = ResultJson::array();
      for (Eigen::Index k = 0; k < r.correlation.cols(); ++k) row.push_back(numOrNull(r.correlation(i, k)));
      matrix.push_back(row);
    }
    j["correlation"] = {{"names", names}, {"matrix", matrix}};
    j["groups"] = ResultJson::array();
    for (const ObservationGroup& g : r.groups)
      j["groups"].push_back({{"name", g.name},
                             {"residuals", g.residuals},
                             {"chi2_per_dof", numOrNull(g.redundancy > 0 ? g.chi2 / g.redundancy
                                                                        : std::numeric_limits<double>::quiet_NaN())}});
    j["outputs"] = stepOutputsJson(o->out, o->report);
    printResult(j, [](const ResultJson& j) {
      std::string t = strf("calibrate refine: %zu targets, %zu plane images; %zu residuals, %zu unknowns; %s after %d "
                           "solve(s): %s\n",
                           j["targets"].get<std::size_t>(), j["plane_images"].get<std::size_t>(),
                           j["residuals"].get<std::size_t>(), j["unknowns"].get<std::size_t>(),
                           j["converged"].get<bool>() ? "converged" : "NOT converged", j["solves"].get<int>(),
                           j["status"].get<std::string>().c_str());
      t += strf("  measured plane distances used: %zu of %zu%s\n", j["distances_used"].get<std::size_t>(),
                j["distances_given"].get<std::size_t>(),
                j["range_report"].get<bool>() ? " (the others were rejected by the range step)" : "");
      t += strf("  s = %.3f; RMS target %.3f px, target range %.2f mm, plane %.2f mm\n", num(j["sigma0"]),
                num(j["rms_target_px"]), num(j["rms_target_range_m"]) * 1e3, num(j["rms_plane_m"]) * 1e3);
      for (const ResultJson& p : j["parameters"]) {
        const std::string name = p["name"].get<std::string>();
        if (p["estimated"].get<bool>())
          t += strf("  %-6s %14.8g +- %-12.4g %s\n", name.c_str(), num(p["value"]), num(p["sigma"]),
                    p["unit"].get<std::string>().c_str());
        else
          t += strf("  %-6s %14.8g  held fixed: %s\n", name.c_str(), num(p["value"]),
                    p["held_reason"].get<std::string>().c_str());
      }
      t += "  correlation:\n        ";
      const ResultJson& c = j["correlation"];
      for (const ResultJson& n : c["names"]) t += strf(" %7s", n.get<std::string>().c_str());
      t += "\n";
      for (std::size_t i = 0; i < c["matrix"].size(); ++i) {
        t += strf("  %-6s", c["names"][i].get<std::string>().c_str());
        for (const ResultJson& v : c["matrix"][i]) t += strf(" %7.3f", num(v));
        t += "\n";
      }
      for (const ResultJson& g : j["groups"])
        t += strf("  %-16s %6zu residuals  chi2/dof %.3f\n", g["name"].get<std::string>().c_str(),
                  g["residuals"].get<std::size_t>(), num(g["chi2_per_dof"]));
      return t + outputsText(j["outputs"]);
    });
  });
}

// ---------------------------------------------------------------------------------------------
// simulate-calibration

void addSimulateCalibration(CLI::App& app) {
  struct Opts {
    std::string truth, out, start;
    CalibrationDataSetOptions ds;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = app.add_subcommand(
      "simulate-calibration",
      "Write a complete synthetic calibration data set made with the simulator: plane images, target board, survey, "
      "validation scenes and the manifests of every step");
  c->add_option("--truth", o->truth, "The true camera: model YAML file or profile")->required();
  c->add_option("-o,--out,--output", o->out, "Output directory (created; must not hold a data set already)")->required();
  c->add_option("--seed", o->ds.seed, "Seed of every noise source")->capture_default_str();
  c->add_option("--start", o->start, "Starting model named by the manifests (default: the truth's profile)");
  c->add_option("--noise-m", o->ds.noise_m, "Range noise sigma [m]")->capture_default_str();
  c->add_option("--survey-noise-m", o->ds.survey_sigma_m, "Survey noise sigma per axis [m]")->capture_default_str();
  c->add_option("--pixel-noise-px", o->ds.pixel_sigma_px, "Noise of the target pixel positions in targets.csv [px]")
      ->capture_default_str();
  c->add_option("--distances", o->ds.distances, "Plane distances (4 images each), >= 12")->capture_default_str();
  c->add_option("--board-jitter-m", o->ds.board_jitter_m,
                "Move the target board by a seeded offset in [-J, J] across the view [m] (0: the built-in pose)")
      ->capture_default_str();
  c->callback([o]() {
    const ScannerParams truth = loadModel(o->truth);
    std::string start = o->start;
    if (start.empty()) start = truth.profile.empty() ? "perceptron5000-paper" : truth.profile;
    const bool start_is_file = !isProfileName(start);
    const ScannerParams start_params = loadModel(start);
    CalibrationDataSetOptions opts = o->ds;
    opts.start_model = start_is_file ? "start.yaml" : start;  // a copy in DIR, so the data set is self-contained
    validate(opts);
    if (::access((o->out + "/range.yaml").c_str(), F_OK) == 0)
      throw InputError(o->out + ": already holds a calibration data set (range.yaml); choose an empty directory");
    const std::string dir = o->out;
    CreatedDirectories created;  // declared before outs: the staged files go first, then the folders
    for (const std::string& d : {dir, dir + "/planes", dir + "/targets", dir + "/validation"}) created.make(d);
    StagedOutputs outs;
    CalibrationDataSet ds;
    try {
      ds = simulateCalibrationDataSet(truth, opts, [&](const std::string& path, const RangeImage& image) {
        writeRangeImage(outs.stage(dir + "/" + path), image);
      }, progressPrinter("simulate-calibration"));
    } catch (const DegenerateError& e) {
      throw DegenerateError(o->truth + ": " + e.what());
    } catch (const InputError& e) {
      throw InputError(o->truth + ": " + e.what());
    }
    for (const DataSetFile& f : ds.files) writeFileAtomically(outs.stage(dir + "/" + f.path), f.text);
    saveModelFile(truth, outs.stage(dir + "/truth.yaml"));
    if (start_is_file) saveModelFile(start_params, outs.stage(dir + "/start.yaml"));
    outs.commit();
    created.keep();
    ResultJson j;
    j["distances"] = ds.distances;
    j["images_per_distance"] = 4;
    j["z_first_m"] = ds.z_first_m;
    j["z_last_m"] = ds.z_last_m;
    j["images"] = ds.images.size();
    j["targets"] = ds.targets;
    j["validation_scenes"] = ds.validation_scenes;
    j["output"] = dir;
    j["target_window_px"] = opts.target_window_px;
    j["board_offset_m"] = {ds.board_offset_m.x(), ds.board_offset_m.y()};
    j["border_targets"] = ResultJson::array();
    for (const BorderTarget& t : ds.border_targets)
      j["border_targets"].push_back({{"id", t.id}, {"row", t.row}, {"col", t.col}});
    j["next"] = "rangenav calibrate range --manifest " + dir + "/range.yaml -o " + dir + "/range-model.yaml --report " +
                dir + "/range.json";
    printResult(j, [](const ResultJson& j) {
      std::string t = strf("simulate-calibration: %d plane distances %.2f-%.2f m x %d images, %zu targets, %zu validation "
                           "scenes -> %s\n",
                           j["distances"].get<int>(), num(j["z_first_m"]), num(j["z_last_m"]),
                           j["images_per_distance"].get<int>(), j["targets"].get<std::size_t>(),
                           j["validation_scenes"].get<std::size_t>(), j["output"].get<std::string>().c_str());
      for (const ResultJson& b : j["border_targets"])
        t += strf("  near the border: %s (row %.1f, col %.1f): its %d px window does not fit; marked in "
                  "targets/approx.csv, `calibrate targets` leaves it out\n",
                  b["id"].get<std::string>().c_str(), num(b["row"]), num(b["col"]), j["target_window_px"].get<int>());
      return t + "  next: " + j["next"].get<std::string>() + "\n";
    });
  });
}

// ---------------------------------------------------------------------------------------------
// report

void addReport(CLI::App& app) {
  struct Opts {
    viz::CalibrationReportOptions r;
    std::string out;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = app.add_subcommand(
      "report", "Quality report of a calibrated model: parameters, range fit, targets, planes and angles under the "
                "mirror and orthogonal models, uncertainty map, verdicts (report.html with its plots inlined, "
                "report.json)");
  c->add_option("--model", o->r.model, "Calibrated model YAML file or profile")->required();
  c->add_option("--validation", o->r.validation, "Validation manifest V.yaml (images, planes, known angles)")->required();
  c->add_option("--truth", o->r.truth, "The true model (simulated data): adds true values, errors and errors in sigma");
  c->add_option("--uncertainty-range-m", o->r.uncertainty_range_m,
                "Beam length of the uncertainty map [m] (default: midway between the standoff and the ambiguity interval)");
  c->add_option("-o,--out,--output", o->out, "Output directory")->required();
  c->callback([o]() {
    viz::CalibrationReportOptions ro = o->r;
    ro.version = RANGENAV_VERSION;
    ro.command_line = commandLine();
    CreatedDirectories created;
    created.make(o->out);
    StagedOutputs outs;
    const viz::CalibrationReport rep =
        viz::makeCalibrationReport(ro, readImageFor, [&](const std::string& name) { return outs.stage(o->out + "/" + name); },
                                   progressPrinter("report"));
    writeFileAtomically(outs.stage(o->out + "/report.json"), rep.json);
    writeFileAtomically(outs.stage(o->out + "/report.html"), rep.html);
    outs.commit();
    created.keep();
    const ReportInputs& in = rep.inputs;
    double sm = 0, so = 0;
    for (const PlaneCheck& p : in.planes) sm += p.rms_mirror_m, so += p.rms_orthogonal_m;
    const double n = static_cast<double>(std::max<std::size_t>(1, in.planes.size()));
    ResultJson j;
    j["planes"] = in.planes.size();
    j["mean_rms_m"] = {{"mirror", numOrNull(sm / n)}, {"orthogonal", numOrNull(so / n)}};
    j["angles"] = in.angles.size();
    j["targets"] = in.targets.size();
    if (in.uncertainty)
      j["uncertainty"] = {{"range_m", numOrNull(in.uncertainty->range_m)},
                          {"source", in.uncertainty->source},
                          {"median_m", numOrNull(in.uncertainty->median_m)},
                          {"max_m", numOrNull(in.uncertainty->max_m)}};
    else
      j["uncertainty"] = nullptr;
    j["verdicts"] = ResultJson::array();
    for (const Verdict& vd : rep.verdicts)
      j["verdicts"].push_back({{"check", vd.check},
                               {"result", vd.informative ? "info" : vd.pass ? "ok" : "FAIL"},
                               {"value", numOrNull(vd.value)},
                               {"rule", vd.rule},
                               {"threshold", numOrNull(vd.threshold)},
                               {"unit", vd.unit},
                               {"count", vd.count},
                               {"pass", vd.pass},
                               {"informative", vd.informative}});
    j["outputs"] = {o->out + "/report.html", o->out + "/report.json"};
    printResult(j, [](const ResultJson& j) {
      std::string t = strf("report: %zu planes (mean RMS %.2f mm mirror, %.2f mm orthogonal), %zu angles, %zu targets\n",
                           j["planes"].get<std::size_t>(), num(j["mean_rms_m"]["mirror"]) * 1e3,
                           num(j["mean_rms_m"]["orthogonal"]) * 1e3, j["angles"].get<std::size_t>(),
                           j["targets"].get<std::size_t>());
      if (!j["uncertainty"].is_null()) {
        const ResultJson& u = j["uncertainty"];
        t += strf("  uncertainty at %.2f m (%s covariance): median %.2f mm, max %.2f mm\n", num(u["range_m"]),
                  u["source"].get<std::string>().c_str(), num(u["median_m"]) * 1e3, num(u["max_m"]) * 1e3);
      }
      for (const ResultJson& v : j["verdicts"]) {
        const char* mark = v["result"].get_ref<const std::string&>().c_str();
        const std::string check = v["check"].get<std::string>(), rule = v["rule"].get<std::string>(),
                          unit = v["unit"].get<std::string>();
        if (v["count"].get<bool>())
          t += strf("  %-4s %s: %lld %s %lld %s\n", mark, check.c_str(), std::llround(num(v["value"])), rule.c_str(),
                    std::llround(num(v["threshold"])), unit.c_str());
        else
          t += strf("  %-4s %s: %.5g %s %.5g %s\n", mark, check.c_str(), num(v["value"]), rule.c_str(),
                    num(v["threshold"]), unit.c_str());
      }
      return t + strf("  -> %s, %s\n", j["outputs"][0].get<std::string>().c_str(), j["outputs"][1].get<std::string>().c_str());
    });
  });
}

}  // namespace

void addCalibrateCommand(CLI::App& app) {
  CLI::App* c = app.add_subcommand("calibrate", "Calibrate the camera: range (r0, delta), fov (H, V, H0, V0), refine (joint)");
  c->require_subcommand(1);
  addRange(*c);
  addFov(*c);
  addRefine(*c);
  addCalibrateTargetsCommand(*c);
}

void addSimulateCalibrationCommand(CLI::App& app) { addSimulateCalibration(app); }

namespace {
std::string& commandLineText() {
  static std::string text;
  return text;
}
}  // namespace

void setCommandLine(int argc, char** argv) {
  std::string& t = commandLineText();
  t.clear();
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    const bool plain = !a.empty() && a.find_first_of(" \t'\"\\$`") == std::string::npos;
    t += (i ? " " : "") + (plain ? a : "'" + a + "'");
  }
}

const std::string& commandLine() { return commandLineText(); }
void addReportCommand(CLI::App& app) { addReport(app); }

}  // namespace rangenav::cli
