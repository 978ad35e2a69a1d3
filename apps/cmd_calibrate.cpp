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
#include "calibration/FovCalibration.hpp"
#include "calibration/Manifest.hpp"
#include "calibration/RangeCalibration.hpp"
#include "calibration/Refinement.hpp"
#include "calibration/Report.hpp"
#include "camera/ConversionTable.hpp"
#include "camera/ModelConfig.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "filters/PlaneExtraction.hpp"
#include "io/RangeIO.hpp"
#include "sim/Scene.hpp"
#include "sim/Simulator.hpp"
#include "viz/Charts.hpp"

namespace rangenav::cli {

namespace {

std::string baseName(const std::string& path) {
  const auto s = path.find_last_of('/');
  return s == std::string::npos ? path : path.substr(s + 1);
}

/// Reads a range image named at `place` and checks that it matches the model's image size.
RangeImage readImageFor(const std::string& file, const std::string& place, const ScannerParams& model) {
  RangeImage img;
  try {
    img = readRangeImage(file);
  } catch (const InputError& e) {
    throw InputError(place + ": " + e.what());
  }
  if (img.rows != model.rows || img.cols != model.cols)
    throw InputError(place + ": " + file + ": image is " + std::to_string(img.rows) + "x" + std::to_string(img.cols) +
                     " (rows x cols) but the model expects " + std::to_string(model.rows) + "x" +
                     std::to_string(model.cols));
  return img;
}

ScannerParams loadModelAt(const std::string& model, const std::string& place) {
  try {
    return loadModel(model);
  } catch (const InputError& e) {
    throw ConfigError(place + ": " + e.what());
  }
}

/// Runs f(); a DegenerateError gets `where` in front, so the user knows which data set it was.
template <typename F>
auto degenerateIn(const std::string& where, F f) -> decltype(f()) {
  try {
    return f();
  } catch (const DegenerateError& e) {
    throw DegenerateError(where + ": degenerate data: " + e.what());
  }
}

TargetsCsv loadTargetsFor(const std::string& path, const ScannerParams& model) {
  TargetsCsv t = loadTargetsCsv(path);
  checkTargetsInImage(t, model);
  return t;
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
  c.add_option("-o,--output", out, "Output model YAML")->required();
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

/// Creates a directory (true) unless it exists (false).
bool makeDir(const std::string& d) {
  if (::mkdir(d.c_str(), 0755) == 0) return true;
  if (errno != EEXIST) throw IoError(d + ": cannot create directory");
  return false;
}

/// Directories a command created; removed again (if still empty) unless keep() was called, so a
/// failed command leaves nothing behind.
class CreatedDirs {
public:
  CreatedDirs() = default;
  CreatedDirs(const CreatedDirs&) = delete;
  CreatedDirs& operator=(const CreatedDirs&) = delete;
  void make(const std::string& d) {
    if (makeDir(d)) dirs_.push_back(d);
  }
  void keep() { dirs_.clear(); }
  ~CreatedDirs() {
    for (auto it = dirs_.rbegin(); it != dirs_.rend(); ++it) ::rmdir(it->c_str());
  }

private:
  std::vector<std::string> dirs_;
};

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
    const CalibrationManifest m = loadCalibrationManifest(o->manifest);
    const ScannerParams start = loadModelAt(m.model, m.model_place);
    if (m.images.empty())
      throw DegenerateError(o->manifest + ": degenerate data: no plane images (calibrate range needs images at 3 or "
                                          "more distances)");
    std::vector<RangeImageSet> sets;
    std::vector<std::string> names;
    std::map<double, std::size_t> set_of;
    for (const ManifestImage& im : m.images) {
      if (!std::isfinite(im.z_m)) throw ConfigError(im.place + ": image " + im.file + " has no z_m (its measured distance [m])");
      auto it = set_of.find(im.z_m);
      if (it == set_of.end()) {
        it = set_of.emplace(im.z_m, sets.size()).first;
        sets.push_back({});
        sets.back().distance_m = im.z_m;
      }
      sets[it->second].images.push_back(readImageFor(im.file, im.place, start));
      sets[it->second].names.push_back(im.file);
    }
    for (const RangeImageSet& s : sets)
      for (const std::string& n : s.names) names.push_back(n);
    RangeCalibrationOptions ro;
    ro.window = m.window_px;
    ro.fit.distance_sigma_m = m.plane_distance_sigma_m;
    std::string report;
    ScannerParams result;
    std::map<std::string, double> sig;
    if (!m.targets.empty()) {
      const TargetsCsv t = loadTargetsFor(m.targets, start);
      AlternatingOptions ao;
      ao.range = ro;
      const AlternatingResult a = degenerateIn(o->manifest, [&] { return calibrateAlternating(sets, t.targets, start, ao); });
      report = rangeReportJson(a.range, names, &a);
      result = a.params;
      sig = {{"r0", a.range.fit.standoff_sigma_units}, {"delta", a.range.fit.range_unit_sigma_m},
             {"H", rad2deg(a.fov.h_fov_sigma)}, {"V", rad2deg(a.fov.v_fov_sigma)},
             {"H0", rad2deg(a.fov.h_offset_sigma)}, {"V0", rad2deg(a.fov.v_offset_sigma)}};
      std::printf("calibrate range: %zu images at %zu distances and %zu targets; range and FOV steps alternated for %zu "
                  "rounds (%s)\n",
                  m.images.size(), sets.size(), t.targets.size(), a.rounds.size(), a.converged ? "converged" : "NOT converged");
      for (const AlternatingRound& r : a.rounds)
        std::printf("  round %d: centre pixel (%.2f, %.2f)  r0 %.4f  delta %.9f  H0 %.5f deg  V0 %.5f deg\n", r.round,
                    r.centre_row, r.centre_col, r.standoff_units, r.range_unit_m, rad2deg(r.h_offset_rad), rad2deg(r.v_offset_rad));
      std::printf("  %d of %zu distances inliers, RMS %.3f range units; FOV RMS %.3f px\n", a.range.fit.inliers,
                  a.range.fit.table.size(), a.range.fit.rms_units, a.fov.rms_px);
    } else {
      const RangeCalibrationResult r = degenerateIn(o->manifest, [&] { return calibrateRange(sets, start, ro); });
      report = rangeReportJson(r, names, nullptr);
      result = r.params;
      sig = {{"r0", r.fit.standoff_sigma_units}, {"delta", r.fit.range_unit_sigma_m}};
      std::printf("calibrate range: %zu images at %zu distances, centre-FOV pixel (%.2f, %.2f); %d inlier distances, RMS "
                  "%.3f range units\n",
                  m.images.size(), sets.size(), r.centre_row, r.centre_col, r.fit.inliers, r.fit.rms_units);
    }
    printParameters(result, sig);
    writeStepOutputs(result, o->out, o->report, [&] { return report; });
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
    const ScannerParams start = loadModel(o->model);
    const TargetsCsv t = loadTargetsFor(o->targets, start);
    FovOptions fo;
    fo.iterate = !o->once;
    const FovResult f = degenerateIn(o->targets, [&] { return calibrateFov(t.targets, start, fo); });
    std::printf("calibrate fov: %zu targets, RMS %.3f px (alpha %.4f deg, beta %.4f deg)\n", t.targets.size(), f.rms_px,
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
    const CalibrationManifest m = loadCalibrationManifest(o->manifest);
    const ScannerParams start = loadModelAt(m.model, m.model_place);
    std::vector<FovTarget> targets;
    if (!m.targets.empty()) targets = loadTargetsFor(m.targets, start).targets;
    std::vector<PlaneObservation> planes;
    for (const ManifestImage& im : m.images) {
      PlaneObservation po;
      po.name = im.file;
      po.image = readImageFor(im.file, im.place, start);
      po.distance_m = im.z_m;
      planes.push_back(std::move(po));
    }
    // Measured distances only where the range step trusted them: an inlier distance, and an image
    // whose centre median agrees with that distance's most consistent median within 2 units.
    std::size_t distances_used = 0, distances_given = 0;
    if (!m.range_report.empty()) {
      nlohmann::json rr;
      try {
        rr = nlohmann::json::parse(readFile(m.range_report));
        std::map<double, std::pair<bool, double>> row_of;  // distance -> (inlier, median)
        for (const auto& r : rr.at("fit").at("table"))
          row_of[r.at("distance_m").get<double>()] = {r.at("inlier").get<bool>(), r.at("range_units").get<double>()};
        std::map<std::string, double> median_of;
        for (const auto& s : rr.at("samples")) median_of[baseName(s.at("image").get<std::string>())] = s.at("centre_median_units").get<double>();
        for (PlaneObservation& po : planes) {
          if (!std::isfinite(po.distance_m)) continue;
          const auto row = row_of.find(po.distance_m);
          const auto med = median_of.find(baseName(po.name));
          const bool trusted = row != row_of.end() && row->second.first && med != median_of.end() &&
                               std::fabs(med->second - row->second.second) <= 2.0;
          if (!trusted) po.distance_m = std::numeric_limits<double>::quiet_NaN();
        }
      } catch (const nlohmann::json::exception& e) {
        throw FormatError(m.range_report + ": not a `calibrate range` report: " + e.what());
      }
    }
    for (const PlaneObservation& po : planes) distances_used += std::isfinite(po.distance_m);
    for (const ManifestImage& im : m.images) distances_given += std::isfinite(im.z_m);
    if (targets.empty() && planes.empty())
      throw DegenerateError(o->manifest + ": degenerate data: neither targets nor plane images to refine from");
    RefineOptions ro;
    ro.pixel_sigma_px = m.pixel_sigma_px;
    ro.survey_sigma_m = m.survey_sigma_m;
    ro.range_sigma_m = m.range_sigma_m;
    ro.plane_distance_sigma_m = m.plane_distance_sigma_m;
    ro.samples_per_plane = m.samples_per_plane;
    ro.candidates.clear();
    for (RefineParam p : allRefineParams())
      if (std::find(m.hold.begin(), m.hold.end(), p) == m.hold.end()) ro.candidates.push_back(p);
    RefineResult r = degenerateIn(o->manifest, [&] { return refineCalibration(targets, planes, start, ro); });
    // The parameters the manifest holds appear in the output too, with that reason.
    for (RefineParam p : m.hold) {
      RefinedParameter rp;
      rp.which = p;
      rp.name = toString(p);
      rp.unit = unitOf(p);
      rp.start = rp.value = getParam(start, p);
      rp.held_reason = "held by the manifest (hold:)";
      r.parameters.push_back(rp);
    }
    std::stable_sort(r.parameters.begin(), r.parameters.end(),
                     [](const RefinedParameter& a, const RefinedParameter& b) { return a.which < b.which; });
    std::printf("calibrate refine: %zu targets, %zu plane images; %zu residuals, %zu unknowns; %s after %d solve(s): %s\n",
                targets.size(), planes.size(), r.residuals, r.unknowns, r.converged ? "converged" : "NOT converged",
                r.solves, r.status.c_str());
    std::printf("  measured plane distances used: %zu of %zu%s\n", distances_used, distances_given,
                m.range_report.empty() ? "" : " (the others were rejected by the range step)");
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
    writeStepOutputs(r.params, o->out, o->report, [&] { return refineReportJson(r); });
  });
}

// ---------------------------------------------------------------------------------------------
// simulate-calibration

/// A second validation scene: boxes at known yaw angles on a floor before a wall.
const char* kBoxesScene = R"(# validation-boxes: three boxes at known angles (yaw 20, 40 and 70 deg) on a floor in front of a
# wall, scanner 1.2 m above the floor, tilted down 10 deg. Frames as in calibration-room.
name: validation-boxes
sensor:
  position_m: [0, 0, 0]
  rpy_deg: [10, 0, 0]
objects:
  - {type: plane, id: 1, reflectance: 0.45, point_m: [0, -1.2, 0], normal: [0, 1, 0]}
  - {type: plane, id: 2, reflectance: 0.6, point_m: [0, 0, 5.0], normal: [0, 0, -1]}
  - {type: box, id: 10, reflectance: 0.7, center_m: [-1.0, -0.85, 3.2], size_m: [0.7, 0.7, 0.7], rpy_deg: [0, 20, 0]}
  - {type: box, id: 20, reflectance: 0.7, center_m: [0.1, -0.9, 3.6], size_m: [0.8, 0.6, 0.5], rpy_deg: [0, 40, 0]}
  - {type: box, id: 30, reflectance: 0.7, center_m: [1.2, -0.8, 3.0], size_m: [0.6, 0.8, 0.6], rpy_deg: [0, 70, 0]}
)";

std::string surfaceName(const Scene& scene, std::uint32_t label) {
  const SceneObject* o = scene.objectOfLabel(label);
  if (!o) return "surface-" + std::to_string(label);
  if (o->type == ShapeType::Box) {
    static const char* faces[] = {"px", "nx", "py", "ny", "pz", "nz"};
    return "box" + std::to_string(o->id) + "-" + faces[label - o->id];
  }
  return toString(o->type) + "-" + std::to_string(label);
}

/// Seed pixels of the planar surfaces of a simulated scene: for every surface with at least
/// min_pixels valid pixels, the pixel nearest its pixel centroid whose (2 half + 1)^2 window is
/// all that surface and all valid.
std::vector<std::pair<std::uint32_t, std::pair<int, int>>> seedPixels(const SimResult& sim,
                                                                      const std::vector<std::uint32_t>& labels,
                                                                      std::size_t min_pixels, int half) {
  const RangeImage& img = sim.image;
  std::vector<std::pair<std::uint32_t, std::pair<int, int>>> out;
  for (std::uint32_t label : labels) {
    double sr = 0, sc = 0;
    std::size_t n = 0;
    for (int r = 0; r < img.rows; ++r)
      for (int c = 0; c < img.cols; ++c) {
        const std::size_t i = img.index(r, c);
        if (sim.truth_label[i] == label && img.valid[i]) sr += r, sc += c, ++n;
      }
    if (n < min_pixels) continue;
    const double cr = sr / n, cc = sc / n;
    double best = 1e300;
    std::pair<int, int> seed{-1, -1};
    for (int r = half; r < img.rows - half; ++r)
      for (int c = half; c < img.cols - half; ++c) {
        const double d = (r - cr) * (r - cr) + (c - cc) * (c - cc);
        if (d >= best || sim.truth_label[img.index(r, c)] != label) continue;
        bool clean = true;
        for (int dr = -half; dr <= half && clean; ++dr)
          for (int dc = -half; dc <= half && clean; ++dc) {
            const std::size_t j = img.index(r + dr, c + dc);
            clean = sim.truth_label[j] == label && img.valid[j];
          }
        if (clean) best = d, seed = {r, c};
      }
    if (seed.first >= 0) out.push_back({label, seed});
  }
  return out;
}

std::string num(double v, int prec = 6) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}

void addSimulateCalibration(CLI::App& app) {
  struct Opts {
    std::string truth, out, start;
    std::uint64_t seed = 1;
    double noise_m = 0.002, survey_m = 0.001, pixel_px = 0.1;
    int distances = 14;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = app.add_subcommand(
      "simulate-calibration",
      "Write a complete synthetic calibration data set made with the simulator: plane images, target board, survey, "
      "validation scenes and the manifests of every step");
  c->add_option("--truth", o->truth, "The true camera: model YAML file or profile")->required();
  c->add_option("-o,--output", o->out, "Output directory (created; must not hold a data set already)")->required();
  c->add_option("--seed", o->seed, "Seed of every noise source")->capture_default_str();
  c->add_option("--start", o->start, "Starting model named by the manifests (default: the truth's profile)");
  c->add_option("--noise-m", o->noise_m, "Range noise sigma [m]")->capture_default_str();
  c->add_option("--survey-noise-m", o->survey_m, "Survey noise sigma per axis [m]")->capture_default_str();
  c->add_option("--pixel-noise-px", o->pixel_px, "Noise of the target pixel positions in targets.csv [px]")->capture_default_str();
  c->add_option("--distances", o->distances, "Plane distances (4 images each), >= 12")->capture_default_str();
  c->callback([o]() {
    const ScannerParams truth = loadModel(o->truth);
    std::string start = o->start;
    if (start.empty()) start = truth.profile.empty() ? "perceptron5000-paper" : truth.profile;
    const bool start_is_file = !isProfileName(start);
    const ScannerParams start_params = loadModel(start);
    if (start_is_file) start = "start.yaml";  // a copy in DIR, so the data set is self-contained
    if (o->distances < 12 || o->distances > 40) throw InputError("--distances: expected 12 to 40, got " + std::to_string(o->distances));
    if (!(o->noise_m >= 0) || !(o->survey_m >= 0) || !(o->pixel_px >= 0))
      throw InputError("--noise-m, --survey-noise-m, --pixel-noise-px: expected values >= 0");
    if (::access((o->out + "/range.yaml").c_str(), F_OK) == 0)
      throw InputError(o->out + ": already holds a calibration data set (range.yaml); choose an empty directory");

    const ScannerModel model(truth);
    const Simulator sim(model);
    std::mt19937_64 rng(o->seed);
    std::normal_distribution<double> g(0.0, 1.0);
    std::uint64_t sim_seed = o->seed * 1000003ULL;
    auto simOpts = [&](int supersample) {
      SimOptions so;
      so.noise_m = o->noise_m;
      so.seed = ++sim_seed;
      so.intensity_supersample = supersample;
      so.threads = 2;
      return so;
    };

    // Plane images: a 2 m x 2 m board (2 cm thick) perpendicular to the centre ray (the z axis) at
    // each distance, from just beyond the standoff to where the board's corners would wrap.
    const double z_first = truth.standoffDistance() + 0.25;
    const double z_last = truth.maxPathLength() - 0.5;
    if (!(z_last > z_first + 1.0))
      throw InputError(o->truth + ": standoff and ambiguity interval leave no room for plane distances");
    const int nd = o->distances;
    const int blunder_distance = nd / 3;           // every image of it: the tape read 8 cm short
    const int bumped_distance = (2 * nd) / 3;      // its image 'c': the board was bumped 15 cm back
    const int tilted_distance = 1;                 // its image 'd': tilted 20 deg about an off-centre axis
    const std::string dir = o->out;
    CreatedDirs created;  // declared before outs: the staged files go first, then the folders
    for (const std::string& d : {dir, dir + "/planes", dir + "/targets", dir + "/validation"}) created.make(d);
    StagedOutputs outs;
    std::ostringstream range_yaml, refine_yaml;
    range_yaml << "# Range calibration (paper 2.3.1) of the simulated data set; alternates with the FOV step\n"
               << "# because `targets` is given. Planted outliers: every image at z index " << blunder_distance + 1
               << " is 8 cm farther than its z_m (a misread tape: LMedS must reject that distance); image 'c' at\n"
               << "# index " << bumped_distance + 1 << " is 15 cm farther (the median of the four medians ignores it); image 'd' at index "
               << tilted_distance + 1 << " is tilted 20 deg.\n"
               << "model: " << start << "\nimages:\n";
    refine_yaml << "# Joint refinement: started from the closed-form result (fov-model.yaml, written by\n"
                << "# `calibrate fov`). Each plane's pose is a nuisance parameter; its measured z_m is used only\n"
                << "# where the range step (range.json) accepted it: inlier distance, consistent image.\n"
                << "# The mirror geometry (h1, h2, theta, l) is known from the design and held: with every target at\n"
                << "# 4.3-5 m, h2 trades with r0 (correlation 0.99) and would move r0 by about its own sigma.\n"
                << "model: fov-model.yaml\ntargets: targets/targets.csv\nrange_report: range.json\n"
                << "hold: [h2, h1, theta, l]\nimages:\n";
    const char* tags = "abcd";
    for (int k = 0; k < nd; ++k) {
      const double z = z_first + (z_last - z_first) * k / (nd - 1.0);
      const double z_measured = z + o->survey_m * g(rng);
      for (int i = 0; i < 4; ++i) {
        double z_true = z + (k == blunder_distance ? 0.08 : 0.0) + (k == bumped_distance && i == 2 ? 0.15 : 0.0);
        double tilt = (k == tilted_distance && i == 3) ? 20.0 : 0.0;
        const double x_centre = tilt != 0.0 ? 0.25 : 0.0;   // tilt about a vertical axis 25 cm beside the centre ray
        Scene scene;
        scene.name = "plane";
        SceneObject board;
        board.type = ShapeType::Box;
        board.id = 1;
        board.reflectance = 0.5;
        board.size_m = Eigen::Vector3d(2.0, 2.0, 0.02);
        const Eigen::Matrix3d R = rotationFromRpy(0.0, deg2rad(tilt), 0.0);
        // Front face (the box's -z face) through (x_centre, 0, z_true), rotated about that vertical axis.
        board.T_world_object.linear() = R;
        board.T_world_object.translation() = Eigen::Vector3d(x_centre, 0.0, z_true) + R * Eigen::Vector3d(-x_centre, 0.0, 0.01);
        scene.objects.push_back(board);
        const SimResult r = sim.run(scene, Eigen::Isometry3d::Identity(), simOpts(1));
        char name[64];
        std::snprintf(name, sizeof name, "planes/plane_%02d_%c.pcd", k + 1, tags[i]);
        writeRangeImage(outs.stage(dir + "/" + name), r.image);
        range_yaml << "  - {file: " << name << ", z_m: " << num(z_measured, 4) << "}\n";
        refine_yaml << "  - {file: " << name << ", z_m: " << num(z_measured, 4) << "}\n";
      }
    }
    range_yaml << "targets: targets/targets.csv\n";

    // Target board: the built-in scene, intensity supersampled; survey, approximate and measured
    // pixel positions of every disc centre.
    const Scene board = loadScene("target-board");
    const SimResult rb = sim.run(board, board.T_world_sensor, simOpts(4));
    writeRangeImage(outs.stage(dir + "/targets/board.range"), rb.image);
    std::vector<FovTarget> targets;
    std::ostringstream survey, approx;
    survey << "id,x_m,y_m,z_m\n";
    approx << "id,row,col\n";
    survey.precision(10);
    const Eigen::Isometry3d T_sensor_world = board.T_world_sensor.inverse();
    for (const SceneObject& ob : board.objects) {
      if (ob.type != ShapeType::Disc) continue;
      const Eigen::Vector3d p = T_sensor_world * ob.T_world_object.translation();
      PixelCoordinate pc{};
      try {
        pc = model.fromPoint(p);
      } catch (const DegenerateError&) {
        continue;
      }
      if (!pc.in_image || pc.row < 3 || pc.col < 3 || pc.row > truth.rows - 4 || pc.col > truth.cols - 4) continue;
      FovTarget t;
      t.id = "t" + std::to_string(ob.id);
      t.position_m = p + o->survey_m * Eigen::Vector3d(g(rng), g(rng), g(rng));
      t.row = pc.row + o->pixel_px * g(rng);
      t.col = pc.col + o->pixel_px * g(rng);
      t.range_units = pc.range_units + o->noise_m * g(rng) / truth.range_unit_m;
      targets.push_back(t);
      survey << t.id << "," << t.position_m.x() << "," << t.position_m.y() << "," << t.position_m.z() << "\n";
      approx << t.id << "," << std::lround(pc.row) << "," << std::lround(pc.col) << "\n";
    }
    if (targets.size() < 6) throw DegenerateError(o->truth + ": fewer than 6 targets of the target board are in view");
    writeFileAtomically(outs.stage(dir + "/targets/survey.csv"), survey.str());
    writeFileAtomically(outs.stage(dir + "/targets/approx.csv"), approx.str());
    writeFileAtomically(outs.stage(dir + "/targets/targets.csv"), targetsCsvText(targets, true));

    // Validation scenes: the calibration room and the boxes scene, seed pixels and known angles.
    std::ostringstream val;
    val << "# Validation of the calibrated model: planes by seed pixel, known angles from the scenes' geometry.\n"
        << "start_model: " << start << "\nreports: {range: range.json, fov: fov.json, refine: refine.json}\n"
        << "targets: targets/targets.csv\nimages:\n";
    const std::vector<std::pair<std::string, Scene>> scenes = {
        {"room", loadScene("calibration-room")}, {"boxes", parseSceneYaml(kBoxesScene, "validation-boxes")}};
    writeFileAtomically(outs.stage(dir + "/validation/boxes.scene.yaml"), kBoxesScene);
    for (const auto& sc : scenes) {
      const SimResult rv = sim.run(sc.second, sc.second.T_world_sensor, simOpts(1));
      const std::string file = "validation/" + sc.first + ".range";
      writeRangeImage(outs.stage(dir + "/" + file), rv.image);
      const auto surfaces = sc.second.planarSurfacesInSensorFrame();
      std::vector<std::uint32_t> labels;
      for (const auto& s : surfaces) labels.push_back(s.first);
      const auto seeds = seedPixels(rv, labels, 1500, 6);
      val << "  - file: " << file << "\n    planes:\n";
      for (const auto& s : seeds)
        val << "      - {id: " << surfaceName(sc.second, s.first) << ", pixel: [" << s.second.first << ", "
            << s.second.second << "]}\n";
      val << "    angles:\n";
      for (std::size_t a = 0; a < seeds.size(); ++a)
        for (std::size_t b = a + 1; b < seeds.size(); ++b) {
          Eigen::Vector3d na, nb;
          for (const auto& s : surfaces) {
            if (s.first == seeds[a].first) na = s.second.normal;
            if (s.first == seeds[b].first) nb = s.second.normal;
          }
          val << "      - {a: " << surfaceName(sc.second, seeds[a].first) << ", b: " << surfaceName(sc.second, seeds[b].first)
              << ", known_deg: " << num(rad2deg(segcompAngle(na, nb)), 4) << "}\n";
        }
    }
    writeFileAtomically(outs.stage(dir + "/range.yaml"), range_yaml.str());
    writeFileAtomically(outs.stage(dir + "/refine.yaml"), refine_yaml.str());
    writeFileAtomically(outs.stage(dir + "/validation.yaml"), val.str());
    saveModelFile(truth, outs.stage(dir + "/truth.yaml"));
    if (start_is_file) saveModelFile(start_params, outs.stage(dir + "/start.yaml"));
    outs.commit();
    created.keep();
    std::printf("simulate-calibration: %d plane distances %.2f-%.2f m x 4 images, %zu targets, 2 validation scenes -> %s\n",
                nd, z_first, z_last, targets.size(), dir.c_str());
    std::printf("  next: rangenav calibrate range --manifest %s/range.yaml -o %s/range-model.yaml --report %s/range.json\n",
                dir.c_str(), dir.c_str(), dir.c_str());
  });
}

// ---------------------------------------------------------------------------------------------
// report

/// The report's PNG plots (viz/ headless VTK charts), staged in `dir`; returns their names.
std::vector<std::string> reportPlots(const ReportInputs& in, const std::string& dir, StagedOutputs& outs) {
  std::vector<std::string> names;
  auto stage = [&](const std::string& name) {
    names.push_back(name);
    return outs.stage(dir + "/" + name);
  };
  if (!in.range_json.empty()) {
    const nlohmann::json r = nlohmann::json::parse(in.range_json);
    const nlohmann::json& f = r.at("fit");
    viz::Series inl{"inlier distances", {}, {}, true}, outl{"outliers (LMedS)", {}, {}, true}, line{"fit", {}, {}, false},
        res{"residual", {}, {}, true};
    double zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
    for (const nlohmann::json& t : f.at("table")) {
      const double z = t.at("distance_m").get<double>(), u = t.at("range_units").get<double>();
      viz::Series& dst = t.at("inlier").get<bool>() ? inl : outl;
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
    viz::ChartSpec c;
    c.title = "Range vs distance at the centre-FOV pixel";
    c.x_label = "plane distance z [m]";
    c.y_label = "range [range units]";
    c.series = {line, inl};
    if (!outl.x.empty()) c.series.push_back(outl);
    viz::plotChart(c, stage("range_fit.png"));
    viz::ChartSpec rc;
    rc.title = "Range-fit residuals (outliers included)";
    rc.x_label = "plane distance z [m]";
    rc.y_label = "residual [range units]";
    rc.series = {res};
    viz::plotChart(rc, stage("range_residuals.png"));
  }
  if (!in.targets.empty()) {
    viz::Series s{"target residual", {}, {}, true};
    for (std::size_t i = 0; i < in.targets.size(); ++i) {
      s.x.push_back(static_cast<double>(i + 1));
      s.y.push_back(in.targets[i].residual_px);
    }
    viz::ChartSpec c;
    c.title = "Target residuals under the model, worst first";
    c.x_label = "rank";
    c.y_label = "residual [px]";
    c.series = {s};
    viz::plotChart(c, stage("targets.png"));
  }
  if (!in.planes.empty()) {
    const int rows = in.model.rows, cols = in.model.cols;
    std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> maps;
    std::vector<double> all_m, all_o;
    for (const PlaneCheck& p : in.planes) {
      auto& m = maps[p.image];
      if (m.first.empty()) {
        m.first.assign(static_cast<std::size_t>(rows) * cols, std::numeric_limits<double>::quiet_NaN());
        m.second = m.first;
      }
      for (std::size_t k = 0; k < p.indices.size(); ++k) {
        m.first[p.indices[k]] = p.residuals_mirror_m[k] * 1e3;
        m.second[p.indices[k]] = p.residuals_orthogonal_m[k] * 1e3;
        all_m.push_back(p.residuals_mirror_m[k] * 1e3);
        all_o.push_back(p.residuals_orthogonal_m[k] * 1e3);
      }
    }
    for (const auto& m : maps) {
      const std::string stem = m.first.substr(0, m.first.find_last_of('.'));
      viz::plotImageMap(m.second.first, rows, cols, "Plane residuals, calibrated mirror model: " + m.first, "residual [mm]",
                        stage(stem + "_residuals_mirror.png"));
      viz::plotImageMap(m.second.second, rows, cols, "Plane residuals, orthogonal model: " + m.first, "residual [mm]",
                        stage(stem + "_residuals_orthogonal.png"));
    }
    viz::plotHistogram("Plane residuals, calibrated mirror model", "residual [mm]", all_m, 80,
                       stage("plane_residuals_mirror.png"));
    viz::plotHistogram("Plane residuals, orthogonal model", "residual [mm]", all_o, 80,
                       stage("plane_residuals_orthogonal.png"));
  }
  return names;
}

void addReport(CLI::App& app) {
  struct Opts {
    std::string model, validation, out;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = app.add_subcommand(
      "report", "Quality report of a calibrated model: parameters, range fit, targets, planes and angles under the "
                "mirror and orthogonal models, verdicts (report.html, report.json)");
  c->add_option("--model", o->model, "Calibrated model YAML file or profile")->required();
  c->add_option("--validation", o->validation, "Validation manifest V.yaml (images, planes, known angles)")->required();
  c->add_option("-o,--output", o->out, "Output directory")->required();
  c->callback([o]() {
    ReportInputs in;
    in.model_name = o->model;
    in.model = loadModel(o->model);
    const ValidationManifest v = loadValidationManifest(o->validation);
    in.thresholds = v.thresholds;
    in.start_name = !v.start_model.empty() ? v.start_model : (in.model.profile.empty() ? o->model : in.model.profile);
    in.start = loadModel(in.start_name);
    if (!v.range_report.empty()) in.range_json = readFile(v.range_report);
    if (!v.fov_report.empty()) in.fov_json = readFile(v.fov_report);
    if (!v.refine_report.empty()) in.refine_json = readFile(v.refine_report);
    if (!v.targets.empty()) {
      const TargetsCsv t = loadTargetsFor(v.targets, in.model);
      in.targets = degenerateIn(v.targets, [&] { return checkTargets(t.targets, in.model); });
    }
    ScannerParams mp = in.model;
    mp.model = ModelKind::Mirror;
    const ConversionTable lut{ScannerModel(mp)};
    for (const ValidationImage& vi : v.images) {
      const RangeImage img = readImageFor(vi.file, vi.place, in.model);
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
      auto add = [&](const std::string& id, std::size_t k) {
        check_of[id] = in.planes.size();
        in.planes.push_back(checkPlane(img, found[k].indices, in.model, name, id));
      };
      if (vi.auto_planes) {
        for (std::size_t k = 0; k < found.size(); ++k) add("p" + std::to_string(k), k);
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
          add(p.id, static_cast<std::size_t>(k));
        }
      }
      for (const ValidationAngle& a : vi.angles) {
        const auto ia = check_of.find(a.a), ib = check_of.find(a.b);
        if (ia == check_of.end() || ib == check_of.end()) continue;
        in.angles.push_back(checkAngle(in.planes[ia->second], in.planes[ib->second], a.known_deg));
      }
    }
    CreatedDirs created;
    created.make(o->out);
    StagedOutputs outs;
    in.plots = reportPlots(in, o->out, outs);
    const std::string json = qualityReportJson(in);
    writeFileAtomically(outs.stage(o->out + "/report.json"), json);
    writeFileAtomically(outs.stage(o->out + "/report.html"), qualityReportHtml(json));
    outs.commit();
    created.keep();
    double sm = 0, so = 0;
    for (const PlaneCheck& p : in.planes) sm += p.rms_mirror_m, so += p.rms_orthogonal_m;
    const std::size_t n = std::max<std::size_t>(1, in.planes.size());
    std::printf("report: %zu planes (mean RMS %.2f mm mirror, %.2f mm orthogonal), %zu angles, %zu targets\n",
                in.planes.size(), sm / n * 1e3, so / n * 1e3, in.angles.size(), in.targets.size());
    for (const Verdict& vd : verdicts(in))
      std::printf("  %-4s %s: %.5g %s %.5g %s\n", vd.pass ? "ok" : "FAIL", vd.check.c_str(), vd.value, vd.rule.c_str(),
                  vd.threshold, vd.unit.c_str());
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
void addReportCommand(CLI::App& app) { addReport(app); }

}  // namespace rangenav::cli
