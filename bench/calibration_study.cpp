// rangenav_calibration_study: Monte Carlo study of the calibration's reported uncertainty.
//
// For each camera (the two built-in profiles and one camera unlike them) and each of N seeds it
// simulates the calibration data set that `rangenav simulate-calibration` writes, runs the three
// steps as the README chain does (calibrate range alternating with the FOV step, calibrate targets
// from the intensity image, calibrate fov from the range result with those sub-pixel centres,
// calibrate refine from the FOV result with the data set's refine.yaml), and
// compares every estimated parameter with the truth. It prints, per step and parameter, the RMS
// error, the mean reported sigma and their ratio (1 = honest sigmas; the goal is 0.7-1.4), and the
// mean error (bias). Not a CTest test: it takes minutes. docs/calibration.md shows its output.
//
//   rangenav_calibration_study --cli build/apps/rangenav [--sets 24] [--first-seed 1]
//                              [--cameras paper,segcomp,unlike] [--data DIR] [--jobs 2] [--output table.md]
//
// The data sets come from the `simulate-calibration` command (given by --cli), written to
// DIR/<camera>/seed-<N> (a temporary folder, removed at the end, without --data; with --data they
// are kept and reused by the next run) and read back with the library's manifest and image
// readers, exactly as a user's files are. --jobs 2 calibrates two data sets at once.
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "calibration/CalibrationSteps.hpp"
#include "calibration/FovCalibration.hpp"
#include "calibration/Manifest.hpp"
#include "camera/ModelConfig.hpp"
#include "calibration/RangeCalibration.hpp"
#include "calibration/Refinement.hpp"
#include "calibration/TargetRefinement.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Geometry.hpp"
#include "io/RangeIO.hpp"

using namespace rangenav;
namespace fs = std::filesystem;

namespace {

/// A camera of the study: the truth the data come from and the model the calibration starts at.
struct Camera {
  std::string name;
  ScannerParams truth;
  ScannerParams start;
  std::string start_arg;  ///< --start of simulate-calibration: a profile name, or "" to write start.yaml
};

/// The example data set's truth (configs/calibration/truth-example.yaml), from perceptron5000-paper.
Camera paperCamera() {
  Camera c;
  c.name = "paper";
  c.start = profile("perceptron5000-paper");
  c.truth = c.start;
  c.truth.h_fov_rad = deg2rad(60.62);
  c.truth.v_fov_rad = deg2rad(37.91);
  c.truth.h_offset_rad = deg2rad(-3.62);
  c.truth.v_offset_rad = deg2rad(-1.21);
  c.truth.standoff_units = 651.4;
  c.truth.range_unit_m = 0.0020712;
  c.start_arg = "perceptron5000-paper";
  return c;
}

/// A camera near segcomp-perceptron (angle step "pixels", offsets not zero), started from it.
Camera segcompCamera() {
  Camera c;
  c.name = "segcomp";
  c.start = profile("segcomp-perceptron");
  c.truth = c.start;
  c.truth.h_fov_rad = deg2rad(51.31);
  c.truth.v_fov_rad = deg2rad(37.02);
  c.truth.h_offset_rad = deg2rad(0.41);
  c.truth.v_offset_rad = deg2rad(-0.33);
  c.truth.standoff_units = 824.6;
  c.truth.range_unit_m = 0.0020301;
  c.start_arg = "segcomp-perceptron";
  return c;
}

/// A camera no profile describes: 200 x 240 pixels, nod angle 44 deg, h2 = 5.8 cm, offsets not
/// zero, every FOV and range parameter different from both profiles. The calibration starts from
/// the paper's FOV and range values with the camera's own image size and mirror geometry (known
/// from its design; refine.yaml holds h1, h2, theta, l).
Camera unlikeCamera() {
  Camera c;
  c.name = "unlike";
  c.truth = profile("perceptron5000-paper");
  c.truth.profile.clear();
  c.truth.rows = 200;
  c.truth.cols = 240;
  c.truth.h_fov_rad = deg2rad(55.40);
  c.truth.v_fov_rad = deg2rad(43.20);
  c.truth.h_offset_rad = deg2rad(2.15);
  c.truth.v_offset_rad = deg2rad(-1.62);
  c.truth.standoff_units = 702.5;
  c.truth.range_unit_m = 0.0021150;
  c.truth.h2_m = 0.058;
  c.truth.l_m = -0.058;
  c.truth.nod_angle_rad = deg2rad(44.0);
  c.start = c.truth;
  const ScannerParams paper = profile("perceptron5000-paper");
  c.start.h_fov_rad = paper.h_fov_rad;
  c.start.v_fov_rad = paper.v_fov_rad;
  c.start.h_offset_rad = paper.h_offset_rad;
  c.start.v_offset_rad = paper.v_offset_rad;
  c.start.standoff_units = paper.standoff_units;
  c.start.range_unit_m = paper.range_unit_m;
  return c;
}

/// One estimate of one parameter in one data set.
struct Sample {
  double error = 0.0;  ///< estimate - truth [SI]
  double sigma = 0.0;  ///< reported standard error [SI]
};

/// "step/parameter" -> samples, in first-seen order.
struct Table {
  std::vector<std::string> order;
  std::map<std::string, std::vector<Sample>> samples;
  void add(const std::string& step, const std::string& param, double error, double sigma) {
    const std::string key = step + "/" + param;
    if (!samples.count(key)) order.push_back(key);
    samples[key].push_back({error, sigma});
  }
  /// Refinement observation group -> chi^2 / redundancy of each data set, in first-seen order.
  std::vector<std::string> group_order;
  std::map<std::string, std::vector<double>> group_factors;
  std::vector<double> sigma0;  ///< the refinement's unit-weight s of each data set
  void addGroup(const std::string& name, double factor) {
    if (!group_factors.count(name)) group_order.push_back(name);
    group_factors[name].push_back(factor);
  }
};

int run(const std::string& command) {
  const int rc = std::system(command.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string quote(const std::string& s) { return "'" + s + "'"; }

/// The target board moves by up to this much across the view from seed to seed (a few pixels), so
/// that the centre-finding errors of each target's sub-pixel phase vary between the data sets as
/// they do between a user's calibrations; with the board fixed they would repeat in every data set
/// (a bias the Monte Carlo cannot see, and sigmas that look too large next to the spread) [m].
constexpr double kBoardJitterM = 0.05;

/// Simulates one data set with `cli simulate-calibration` into dir/set unless it is there already
/// (dir/set/done marks a complete one); returns the set's folder.
std::string simulate(const std::string& cli, const Camera& cam, std::uint64_t seed, const std::string& dir) {
  const std::string out = dir + "/set";
  if (fs::exists(out + "/done")) return out;
  fs::remove_all(dir);
  fs::create_directories(dir);
  saveModelFile(cam.truth, dir + "/truth.yaml");
  std::string start = cam.start_arg;
  if (start.empty()) {
    start = dir + "/start.yaml";
    saveModelFile(cam.start, start);
  }
  const std::string cmd = quote(cli) + " simulate-calibration --truth " + quote(dir + "/truth.yaml") + " --start " +
                          quote(start) + " --seed " + std::to_string(seed) + " --board-jitter-m " +
                          std::to_string(kBoardJitterM) + " -o " + quote(out) + " > /dev/null";
  if (run(cmd) != 0) throw IoError("simulate-calibration failed: " + cmd);
  std::ofstream(out + "/done") << "complete\n";
  return out;
}

/// Reads a manifest's image as `rangenav calibrate` does.
RangeImage readManifestImage(const std::string& file, const std::string& place, const ScannerParams& model) {
  RangeImage img;
  try {
    img = readRangeImage(file);
  } catch (const InputError& e) {
    throw InputError(place + ": " + e.what());
  }
  checkImageSize(img.rows, img.cols, model, place + ": " + file + ": image");
  return img;
}

/// Runs the README chain on one data set, with the library steps the CLI verbs call (and the
/// files they write in between), and adds every estimate to the table.
void calibrateDataSet(const std::string& set, const Camera& cam, Table& table) {
  const ScannerParams& t = cam.truth;
  // calibrate range --manifest range.yaml -o range-model.yaml --report range.json (alternating
  // with the FOV step: range.yaml names the targets).
  const CalibrationManifest rm = loadCalibrationManifest(set + "/range.yaml");
  const RangeStepResult rs = runRangeStep(rm, readManifestImage);
  if (!rs.alternation) throw InputError(set + "/range.yaml: names no targets; the study expects the alternating step");
  const AlternatingResult& a = *rs.alternation;
  saveModelFile(rs.params, set + "/range-model.yaml");
  std::ofstream(set + "/range.json") << rs.report_json;
  table.add("range", "H", a.params.h_fov_rad - t.h_fov_rad, a.fov.h_fov_sigma);
  table.add("range", "V", a.params.v_fov_rad - t.v_fov_rad, a.fov.v_fov_sigma);
  table.add("range", "H0", a.params.h_offset_rad - t.h_offset_rad, a.fov.h_offset_sigma);
  table.add("range", "V0", a.params.v_offset_rad - t.v_offset_rad, a.fov.v_offset_sigma);
  table.add("range", "r0", a.params.standoff_units - t.standoff_units, a.range.fit.standoff_sigma_units);
  table.add("range", "delta", a.params.range_unit_m - t.range_unit_m, a.range.fit.range_unit_sigma_m);

  // calibrate targets --image targets/board.range --approx targets/approx.csv
  //   --survey targets/survey.csv -o targets/refined.csv: sub-pixel centres from the intensity image.
  const RangeImage board = readRangeImage(set + "/targets/board.range");
  IntensityImage intensity;
  intensity.rows = board.rows;
  intensity.cols = board.cols;
  intensity.value = board.intensity;
  const std::string approx_file = set + "/targets/approx.csv", survey_file = set + "/targets/survey.csv";
  const std::vector<ApproxTarget> approx = parseApproxCsv(readFile(approx_file), approx_file);
  const TargetRefinementResult located = refineTargets(intensity, approx, TargetRefineOptions{}, approx_file);
  writeFileAtomically(set + "/targets/refined.csv",
                      targetsCsvText(joinWithSurvey(located.refined, approx, approx_file,
                                                    parseSurveyCsv(readFile(survey_file), survey_file), survey_file),
                                     false));

  // calibrate fov --model range-model.yaml --targets targets/refined.csv -o fov-model.yaml
  const FovResult f = runFovStep(set + "/targets/refined.csv", rs.params, FovOptions{}).fov;
  saveModelFile(f.params, set + "/fov-model.yaml");
  table.add("fov", "H", f.h_fov_rad - t.h_fov_rad, f.h_fov_sigma);
  table.add("fov", "V", f.v_fov_rad - t.v_fov_rad, f.v_fov_sigma);
  table.add("fov", "H0", f.h_offset_rad - t.h_offset_rad, f.h_offset_sigma);
  table.add("fov", "V0", f.v_offset_rad - t.v_offset_rad, f.v_offset_sigma);

  // calibrate refine --manifest refine.yaml (model: fov-model.yaml, range_report: range.json).
  const RefineResult r = runRefineStep(loadCalibrationManifest(set + "/refine.yaml"), readManifestImage).refine;
  if (!r.converged) throw DegenerateError("refinement did not converge: " + r.status);
  for (const RefinedParameter& p : r.parameters)
    if (p.estimated) table.add("refine", p.name == "delta" ? "delta" : p.name, p.value - getParam(t, p.which), p.sigma);
  for (const ObservationGroup& g : r.groups) table.addGroup(g.name, g.variance_factor);
  table.sigma0.push_back(r.sigma0);
}

/// Display scale and unit of a parameter.
std::pair<double, std::string> display(const std::string& param) {
  if (param == "r0") return {1.0, "unit"};
  if (param == "delta") return {1e9, "nm"};
  if (param == "h1" || param == "h2" || param == "l") return {1e3, "mm"};
  return {180.0 / kPi, "deg"};
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

/// The markdown table of one camera: rows = step/parameter.
std::string cameraTable(const Camera& cam, const Table& table, int sets) {
  std::ostringstream o;
  o << "\n### " << cam.name << " (" << cam.truth.rows << " x " << cam.truth.cols << ", " << sets << " data sets)\n\n"
    << "| step | parameter | unit | RMS error | mean sigma | RMS error / mean sigma | mean error | estimated in |\n"
    << "|---|---|---|---|---|---|---|---|\n";
  for (const std::string& key : table.order) {
    const std::vector<Sample>& s = table.samples.at(key);
    const std::string step = key.substr(0, key.find('/')), param = key.substr(key.find('/') + 1);
    const auto [scale, unit] = display(param);
    double se = 0, ss = 0, me = 0;
    for (const Sample& x : s) {
      se += x.error * x.error;
      ss += x.sigma;
      me += x.error;
    }
    const double n = static_cast<double>(s.size());
    const double rms = std::sqrt(se / n), mean_sigma = ss / n, bias = me / n;
    o << "| " << step << " | " << param << " | " << unit << " | " << fmt("%.4g", rms * scale) << " | "
      << fmt("%.4g", mean_sigma * scale) << " | " << fmt("%.2f", rms / mean_sigma) << " | " << fmt("%+.3g", bias * scale)
      << " | " << s.size() << " of " << sets << " |\n";
  }
  // The refinement's observation groups: chi^2 / redundancy near 1 when the group's sigmas are right.
  auto stats = [](const std::vector<double>& v) {
    double mean = 0, lo = v.empty() ? 0 : v.front(), hi = lo;
    for (const double x : v) mean += x / static_cast<double>(v.size()), lo = std::min(lo, x), hi = std::max(hi, x);
    return std::array<double, 3>{mean, lo, hi};
  };
  o << "\n| refine group | mean chi2 / dof | min | max | data sets |\n|---|---|---|---|---|\n";
  for (const std::string& g : table.group_order) {
    const std::vector<double>& v = table.group_factors.at(g);
    const auto st = stats(v);
    o << "| " << g << " | " << fmt("%.3f", st[0]) << " | " << fmt("%.3f", st[1]) << " | " << fmt("%.3f", st[2]) << " | "
      << v.size() << " |\n";
  }
  std::vector<double> s2;
  for (const double s0 : table.sigma0) s2.push_back(s0 * s0);
  const auto st = stats(s2);
  o << "| all (s^2) | " << fmt("%.3f", st[0]) << " | " << fmt("%.3f", st[1]) << " | " << fmt("%.3f", st[2]) << " | "
    << s2.size() << " |\n";
  return o.str();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Monte Carlo study of the calibration's reported sigmas (RMS error / mean sigma per step and parameter)"};
  std::string cli, output, data, cameras = "paper,segcomp,unlike";
  int sets = 24, jobs = 1;
  std::uint64_t first_seed = 1;
  app.add_option("--cli", cli, "The rangenav executable (its simulate-calibration makes the data sets)")->required();
  app.add_option("--sets", sets, "Seeded data sets per camera")->capture_default_str();
  app.add_option("--first-seed", first_seed, "Seeds first-seed .. first-seed + sets - 1")->capture_default_str();
  app.add_option("--cameras", cameras, "Comma-separated: paper, segcomp, unlike")->capture_default_str();
  app.add_option("--data", data, "Keep the data sets in DIR/<camera>/seed-<N> and reuse those already there");
  app.add_option("--jobs", jobs, "Data sets calibrated at once (1 or 2)")->capture_default_str();
  app.add_option("-o,--output", output, "Also write the tables (markdown) to this file");
  CLI11_PARSE(app, argc, argv);
  try {
    if (sets < 2) throw InputError("--sets: expected at least 2");
    if (jobs < 1 || jobs > 2) throw InputError("--jobs: expected 1 or 2");
    const bool keep = !data.empty();
    if (!keep) {
      char tmpl[] = "/tmp/rangenav-study-XXXXXX";
      if (!::mkdtemp(tmpl)) throw IoError("cannot create a temporary folder in /tmp");
      data = tmpl;
    }
    std::vector<Camera> cams;
    std::stringstream list(cameras);
    for (std::string name; std::getline(list, name, ',');) {
      if (name == "paper") cams.push_back(paperCamera());
      else if (name == "segcomp") cams.push_back(segcompCamera());
      else if (name == "unlike") cams.push_back(unlikeCamera());
      else throw InputError("--cameras: unknown camera '" + name + "' (expected paper, segcomp, unlike)");
    }
    std::ostringstream out;
    out << "`rangenav_calibration_study --sets " << sets << " --first-seed " << first_seed << " --cameras " << cameras
        << "`\n";
    std::cout << out.str();
    for (const Camera& cam : cams) {
      const auto t0 = std::chrono::steady_clock::now();
      // Simulate (one at a time: the simulator uses two threads), then calibrate `jobs` at once.
      std::vector<std::string> folders;
      for (int k = 0; k < sets; ++k) {
        const std::uint64_t seed = first_seed + static_cast<std::uint64_t>(k);
        folders.push_back(simulate(cli, cam, seed, data + "/" + cam.name + "/seed-" + std::to_string(seed)));
        std::fprintf(stderr, "\r%s: %d of %d data sets simulated", cam.name.c_str(), k + 1, sets);
      }
      std::vector<Table> tables(static_cast<std::size_t>(sets));
      std::vector<std::string> errors(static_cast<std::size_t>(sets));
      std::mutex mutex;
      int next = 0, done = 0;
      auto worker = [&] {
        for (;;) {
          int k;
          {
            const std::lock_guard<std::mutex> lock(mutex);
            if (next >= sets) return;
            k = next++;
          }
          const std::size_t ks = static_cast<std::size_t>(k);
          try {
            calibrateDataSet(folders[ks], cam, tables[ks]);
          } catch (const std::exception& e) {
            errors[ks] = cam.name + " seed " + std::to_string(first_seed + ks) + ": " + e.what();
          }
          const std::lock_guard<std::mutex> lock(mutex);
          std::fprintf(stderr, "\r%s: %d of %d data sets calibrated  ", cam.name.c_str(), ++done, sets);
        }
      };
      std::vector<std::thread> pool;
      for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
      for (std::thread& th : pool) th.join();
      for (const std::string& e : errors)
        if (!e.empty()) throw std::runtime_error(e);
      Table table;  // in seed order, whatever order the workers finished in
      for (const Table& t : tables)
        for (const std::string& key : t.order)
          for (const Sample& x : t.samples.at(key)) {
            if (!table.samples.count(key)) table.order.push_back(key);
            table.samples[key].push_back(x);
          }
      for (const Table& t : tables) {
        for (const std::string& g : t.group_order)
          for (const double f : t.group_factors.at(g)) table.addGroup(g, f);
        table.sigma0.insert(table.sigma0.end(), t.sigma0.begin(), t.sigma0.end());
      }
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::fprintf(stderr, " (%.0f s)\n", secs);
      const std::string text = cameraTable(cam, table, sets);
      std::cout << text << std::flush;  // each camera as soon as it is done
      out << text;
    }
    if (!keep) fs::remove_all(data);
    if (!output.empty()) {
      std::ofstream f(output);
      f << out.str();
      if (!f) throw IoError(output + ": cannot write");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rangenav_calibration_study: %s\n", e.what());
    return 2;
  }
  return 0;
}
