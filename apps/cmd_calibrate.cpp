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

void printParameters(const ScannerParams& p, const std::map<std::string, double>& sigma) {
  for (const ReportParameter& d : displayParameters(p)) {
    const auto it = sigma.find(d.name);
    if (it == sigma.end()) continue;
    std::printf("  %-6s %14.8g +- %-12.4g %s\n", d.name.c_str(), d.value, it->second, d.unit.c_str());
  }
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
  std::printf("  -> %s%s\n", out.c_str(), report.empty() ? "" : (", " + report).c_str());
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
    if (r.alternation) {
      const AlternatingResult& a = *r.alternation;
      std::printf("calibrate range: %zu images at %zu distances and %zu targets; range and FOV steps alternated for %zu "
                  "rounds (%s)\n",
                  r.images, r.distances, r.targets, a.rounds.size(), a.converged ? "converged" : "NOT converged");
      for (const AlternatingRound& k : a.rounds)
        std::printf("  round %d: centre pixel (%.2f, %.2f)  r0 %.4f  delta %.9f  H0 %.5f deg  V0 %.5f deg\n", k.round,
                    k.centre_row, k.centre_col, k.standoff_units, k.range_unit_m, rad2deg(k.h_offset_rad), rad2deg(k.v_offset_rad));
      std::printf("  %d of %zu distances inliers, RMS %.3f range units; FOV RMS %.3f px\n", a.range.fit.inliers,
                  a.range.fit.table.size(), a.range.fit.rms_units, a.fov.rms_px);
    } else {
      std::printf("calibrate range: %zu images at %zu distances, centre-FOV pixel (%.2f, %.2f); %d inlier distances, RMS "
                  "%.3f range units\n",
                  r.images, r.distances, r.range.centre_row, r.range.centre_col, r.range.fit.inliers, r.range.fit.rms_units);
    }
    printParameters(r.params, r.sigmas);
    writeStepOutputs(r.params, o->out, o->report, [&] { return r.report_json; });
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
    std::printf("calibrate fov: %zu targets, RMS %.3f px (alpha %.4f deg, beta %.4f deg)\n", st.targets, f.rms_px,
                f.rms_alpha_deg, f.rms_beta_deg);
    printParameters(f.params, {{"H", rad2deg(f.h_fov_sigma)}, {"V", rad2deg(f.v_fov_sigma)},
                               {"H0", rad2deg(f.h_offset_sigma)}, {"V0", rad2deg(f.v_offset_sigma)}});
    std::printf("  worst targets:");
    for (std::size_t i = 0; i < std::min<std::size_t>(3, f.residuals.size()); ++i)
      std::printf(" %s %.3f px (%.4f deg)", f.residuals[i].id.c_str(), f.residuals[i].residual_px, f.residuals[i].residual_deg);
    std::printf("\n");
    writeStepOutputs(f.params, o->out, o->report, [&] { return fovReportJson(f); });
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
    const RefineStepResult st = runRefineStep(loadCalibrationManifest(o->manifest), readImageFor);
    const RefineResult& r = st.refine;
    std::printf("calibrate refine: %zu targets, %zu plane images; %zu residuals, %zu unknowns; %s after %d solve(s): %s\n",
                st.targets, st.planes, r.residuals, r.unknowns, r.converged ? "converged" : "NOT converged",
                r.solves, r.status.c_str());
    std::printf("  measured plane distances used: %zu of %zu%s\n", st.distances_used, st.distances_given,
                st.range_report ? " (the others were rejected by the range step)" : "");
    std::printf("  s = %.3f; RMS target %.3f px, target range %.2f mm, plane %.2f mm\n", r.sigma0, r.rms_pixel_px,
                r.rms_target_range_m * 1e3, r.rms_plane_m * 1e3);
    for (const RefinedParameter& p : r.parameters) {
      const bool deg = p.unit == "rad";
      const double k = deg ? 180.0 / kPi : 1.0;
      if (p.estimated)
        std::printf("  %-6s %14.8g +- %-12.4g %s\n", p.name.c_str(), p.value * k, p.sigma * k, deg ? "deg" : p.unit.c_str());
      else
        std::printf("  %-6s %14.8g  held fixed: %s\n", p.name.c_str(), p.value * k, p.held_reason.c_str());
    }
    std::printf("  correlation:\n        ");
    for (RefineParam e : r.estimated) std::printf(" %7s", toString(e).c_str());
    std::printf("\n");
    for (Eigen::Index i = 0; i < r.correlation.rows(); ++i) {
      std::printf("  %-6s", toString(r.estimated[static_cast<std::size_t>(i)]).c_str());
      for (Eigen::Index k = 0; k < r.correlation.cols(); ++k) std::printf(" %7.3f", r.correlation(i, k));
      std::printf("\n");
    }
    for (const ObservationGroup& g : r.groups)
      std::printf("  %-16s %6zu residuals  chi2/dof %.3f\n", g.name.c_str(), g.residuals,
                  g.redundancy > 0 ? g.chi2 / g.redundancy : std::numeric_limits<double>::quiet_NaN());
    writeStepOutputs(r.params, o->out, o->report, [&] { return st.report_json; });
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
      });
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
    std::printf("simulate-calibration: %d plane distances %.2f-%.2f m x 4 images, %zu targets, %zu validation scenes -> %s\n",
                ds.distances, ds.z_first_m, ds.z_last_m, ds.targets, ds.validation_scenes, dir.c_str());
    for (const BorderTarget& t : ds.border_targets)
      std::printf("  near the border: %s (row %.1f, col %.1f): its %d px window does not fit; marked in "
                  "targets/approx.csv, `calibrate targets` leaves it out\n",
                  t.id.c_str(), t.row, t.col, opts.target_window_px);
    std::printf("  next: rangenav calibrate range --manifest %s/range.yaml -o %s/range-model.yaml --report %s/range.json\n",
                dir.c_str(), dir.c_str(), dir.c_str());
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
        viz::makeCalibrationReport(ro, readImageFor, [&](const std::string& name) { return outs.stage(o->out + "/" + name); });
    writeFileAtomically(outs.stage(o->out + "/report.json"), rep.json);
    writeFileAtomically(outs.stage(o->out + "/report.html"), rep.html);
    outs.commit();
    created.keep();
    const ReportInputs& in = rep.inputs;
    double sm = 0, so = 0;
    for (const PlaneCheck& p : in.planes) sm += p.rms_mirror_m, so += p.rms_orthogonal_m;
    const std::size_t n = std::max<std::size_t>(1, in.planes.size());
    std::printf("report: %zu planes (mean RMS %.2f mm mirror, %.2f mm orthogonal), %zu angles, %zu targets\n",
                in.planes.size(), sm / n * 1e3, so / n * 1e3, in.angles.size(), in.targets.size());
    if (in.uncertainty)
      std::printf("  uncertainty at %.2f m (%s covariance): median %.2f mm, max %.2f mm\n", in.uncertainty->range_m,
                  in.uncertainty->source.c_str(), in.uncertainty->median_m * 1e3, in.uncertainty->max_m * 1e3);
    for (const Verdict& vd : rep.verdicts) {
      const char* mark = vd.informative ? "info" : vd.pass ? "ok" : "FAIL";
      if (vd.count)
        std::printf("  %-4s %s: %lld %s %lld %s\n", mark, vd.check.c_str(), std::llround(vd.value), vd.rule.c_str(),
                    std::llround(vd.threshold), vd.unit.c_str());
      else
        std::printf("  %-4s %s: %.5g %s %.5g %s\n", mark, vd.check.c_str(), vd.value, vd.rule.c_str(), vd.threshold,
                    vd.unit.c_str());
    }
    std::printf("  -> %s/report.html, %s/report.json\n", o->out.c_str(), o->out.c_str());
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
