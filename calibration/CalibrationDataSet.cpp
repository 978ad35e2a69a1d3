// The synthetic calibration data set of `simulate-calibration`: plane images, target board,
// survey, validation scenes and the manifests of every step.
#include "calibration/CalibrationDataSet.hpp"

#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>

#include "calibration/Manifest.hpp"
#include "calibration/TargetRefinement.hpp"
#include "core/Error.hpp"
#include "core/Geometry.hpp"

namespace rangenav {

namespace {

std::string fixed(double v, int prec) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}

/// v rounded to `prec` decimals (as the manifests give measured distances and known angles).
double rounded(double v, int prec) { return std::stod(fixed(v, prec)); }

}  // namespace

void validate(const CalibrationDataSetOptions& o) {
  if (!(o.board_jitter_m >= 0 && o.board_jitter_m <= 0.5))
    throw InputError("--board-jitter-m: expected 0 to 0.5 m, got " + std::to_string(o.board_jitter_m));
  if (o.distances < 12 || o.distances > 40)
    throw InputError("--distances: expected 12 to 40, got " + std::to_string(o.distances));
  if (!(o.noise_m >= 0) || !(o.survey_sigma_m >= 0) || !(o.pixel_sigma_px >= 0))
    throw InputError("--noise-m, --survey-noise-m, --pixel-noise-px: expected values >= 0");
  if (o.start_model.empty()) throw InputError("calibration data set: the starting model has no name");
  if (o.threads < 1) throw InputError("calibration data set: threads: expected >= 1");
}

std::string surfaceName(const Scene& scene, std::uint32_t label) {
  const SceneObject* o = scene.objectOfLabel(label);
  if (!o) return "surface-" + std::to_string(label);
  if (o->type == ShapeType::Box) {
    static const char* faces[] = {"px", "nx", "py", "ny", "pz", "nz"};
    return "box" + std::to_string(o->id) + "-" + faces[label - o->id];
  }
  return toString(o->type) + "-" + std::to_string(label);
}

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

CalibrationDataSet simulateCalibrationDataSet(const ScannerParams& truth, const CalibrationDataSetOptions& o,
                                              const DataSetImageSink& sink, const ProgressCallback& progress) {
  validate(o);
  CalibrationDataSet out;
  const ScannerModel model(truth);
  const Simulator sim(model);
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uint64_t sim_seed = o.seed * 1000003ULL;
  auto simOpts = [&](int supersample) {
    SimOptions so;
    so.noise_m = o.noise_m;
    so.seed = ++sim_seed;
    so.intensity_supersample = supersample;
    so.threads = o.threads;
    return so;
  };
  // The validation scenes of step 3 (file stem, built-in scene).
  const std::vector<std::pair<std::string, std::string>> scenes = {{"room", "calibration-room"},
                                                                   {"boxes", "validation-boxes"}};
  const std::size_t total_images = 4 * static_cast<std::size_t>(o.distances) + 1 + scenes.size();
  auto emit = [&](const std::string& path, const RangeImage& image) {
    sink(path, image);
    out.images.push_back(path);
    report(progress, {"images", out.images.size(), total_images, path});
  };

  // 1. Plane images: the board perpendicular to the centre ray (the z axis) at each distance,
  //    from just beyond the standoff to where the board's corners would wrap.
  const double z_first = truth.standoffDistance() + 0.25;
  const double z_last = truth.maxPathLength() - 0.5;
  if (!(z_last > z_first + 1.0))
    throw InputError("calibration data set: the camera's standoff and ambiguity interval leave no room for plane distances");
  const int nd = o.distances;
  out.distances = nd;
  out.z_first_m = z_first;
  out.z_last_m = z_last;
  out.blunder_distance = nd / 3;        // every image of it: the tape read 8 cm short
  out.bumped_distance = (2 * nd) / 3;   // its image 'c': the board was bumped 15 cm back
  out.tilted_distance = 1;              // its image 'd': tilted 20 deg about an off-centre axis
  CalibrationManifest range, refine;
  range.path = "range.yaml";
  range.model = o.start_model;
  range.targets = "targets/targets.csv";
  refine.path = "refine.yaml";
  refine.model = "fov-model.yaml";
  refine.targets = "targets/targets.csv";
  refine.range_report = "range.json";
  refine.hold = {RefineParam::H2, RefineParam::H1, RefineParam::NodAngle, RefineParam::L};
  const char* tags = "abcd";
  for (int k = 0; k < nd; ++k) {
    const double z = z_first + (z_last - z_first) * k / (nd - 1.0);
    const double z_measured = rounded(z + o.survey_sigma_m * g(rng), 4);
    for (int i = 0; i < 4; ++i) {
      const double z_true = z + (k == out.blunder_distance ? 0.08 : 0.0) + (k == out.bumped_distance && i == 2 ? 0.15 : 0.0);
      const double tilt = (k == out.tilted_distance && i == 3) ? 20.0 : 0.0;
      const double x_centre = tilt != 0.0 ? 0.25 : 0.0;  // tilt about a vertical axis 25 cm beside the centre ray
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
      emit(name, r.image);
      ManifestImage mi;
      mi.file = name;
      mi.z_m = z_measured;
      range.images.push_back(mi);
      refine.images.push_back(mi);
    }
  }

  // 2. Target board: the built-in scene, intensity supersampled; survey, approximate and measured
  //    pixel positions of every disc centre in view.
  Scene board = loadScene("target-board");
  if (o.board_jitter_m > 0) {  // drawn only then: without jitter the noise streams stay as they were
    std::uniform_real_distribution<double> u(-o.board_jitter_m, o.board_jitter_m);
    const double dx = u(rng), dy = u(rng);
    board.T_world_sensor.translation() -= board.T_world_sensor.linear() * Eigen::Vector3d(dx, dy, 0.0);
    out.board_offset_m = Eigen::Vector2d(dx, dy);
  }
  const SimResult rb = sim.run(board, board.T_world_sensor, simOpts(4));
  emit("targets/board.range", rb.image);
  std::vector<FovTarget> targets;
  std::ostringstream survey, approx, marks;
  survey << "id,x_m,y_m,z_m\n";
  approx << "id,row,col\n";
  survey.precision(10);
  TargetRefineOptions window;
  window.window_px = o.target_window_px;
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
    t.position_m = p + o.survey_sigma_m * Eigen::Vector3d(g(rng), g(rng), g(rng));
    t.row = pc.row + o.pixel_sigma_px * g(rng);
    t.col = pc.col + o.pixel_sigma_px * g(rng);
    t.range_units = pc.range_units + o.noise_m * g(rng) / truth.range_unit_m;
    targets.push_back(t);
    survey << t.id << "," << t.position_m.x() << "," << t.position_m.y() << "," << t.position_m.z() << "\n";
    const long ar = std::lround(pc.row), ac = std::lround(pc.col);
    approx << t.id << "," << ar << "," << ac << "\n";
    if (!targetWindowFits(static_cast<double>(ar), static_cast<double>(ac), truth.rows, truth.cols, window)) {
      out.border_targets.push_back({t.id, pc.row, pc.col});
      marks << "# near the border: " << t.id << " (row " << ar << ", col " << ac << "): the " << o.target_window_px
            << " px window of `calibrate targets` does not fit the " << truth.rows << "x" << truth.cols
            << " image; it will be left out\n";
    }
  }
  if (targets.size() < 6) throw DegenerateError("calibration data set: fewer than 6 targets of the target board are in view");
  out.targets = targets.size();
  out.files.push_back({"targets/survey.csv", survey.str()});
  out.files.push_back({"targets/approx.csv", approx.str() + marks.str()});
  out.files.push_back({"targets/targets.csv", targetsCsvText(targets, true)});

  // 3. Validation scenes: the calibration room and the boxes, seed pixels and known angles.
  ValidationManifest val;
  val.path = "validation.yaml";
  val.start_model = o.start_model;
  val.range_report = "range.json";
  val.fov_report = "fov.json";
  val.refine_report = "refine.json";
  val.targets_report = "targets/targets.json";
  val.targets = "targets/targets.csv";
  out.files.push_back({"validation/boxes.scene.yaml", builtinSceneYaml("validation-boxes")});
  for (const auto& sc : scenes) {
    const Scene scene = loadScene(sc.second);
    const SimResult rv = sim.run(scene, scene.T_world_sensor, simOpts(1));
    ValidationImage vi;
    vi.file = "validation/" + sc.first + ".range";
    emit(vi.file, rv.image);
    const auto surfaces = scene.planarSurfacesInSensorFrame();
    std::vector<std::uint32_t> labels;
    for (const auto& s : surfaces) labels.push_back(s.first);
    const auto seeds = seedPixels(rv, labels, 1500, 6);
    for (const auto& s : seeds) {
      ValidationPlane vp;
      vp.id = surfaceName(scene, s.first);
      vp.row = s.second.first;
      vp.col = s.second.second;
      vi.planes.push_back(vp);
    }
    for (std::size_t a = 0; a < seeds.size(); ++a)
      for (std::size_t b = a + 1; b < seeds.size(); ++b) {
        Eigen::Vector3d na = Eigen::Vector3d::Zero(), nb = Eigen::Vector3d::Zero();
        for (const auto& s : surfaces) {
          if (s.first == seeds[a].first) na = s.second.normal;
          if (s.first == seeds[b].first) nb = s.second.normal;
        }
        ValidationAngle va;
        va.a = vi.planes[a].id;
        va.b = vi.planes[b].id;
        va.known_deg = rounded(rad2deg(segcompAngle(na, nb)), 4);
        vi.angles.push_back(va);
      }
    val.images.push_back(vi);
  }
  out.validation_scenes = scenes.size();

  // 4. The manifests.
  std::ostringstream rc, fc;
  rc << "Range calibration (paper 2.3.1) of the simulated data set; alternates with the FOV step\n"
     << "because `targets` is given. Planted outliers: every image at z index " << out.blunder_distance + 1
     << " is 8 cm farther than its z_m (a misread tape: LMedS must reject that distance); image 'c' at\n"
     << "index " << out.bumped_distance + 1 << " is 15 cm farther (the median of the four medians ignores it); image 'd' at index "
     << out.tilted_distance + 1 << " is tilted 20 deg.";
  out.files.push_back({"range.yaml", calibrationManifestYaml(range, rc.str())});
  out.files.push_back(
      {"refine.yaml",
       calibrationManifestYaml(
           refine, "Joint refinement: started from the closed-form result (fov-model.yaml, written by\n"
                   "`calibrate fov`). Each plane's pose is a nuisance parameter; its measured z_m is used only\n"
                   "where the range step (range.json) accepted it: inlier distance, consistent image.\n"
                   "The mirror geometry (h1, h2, theta, l) is known from the design and held: with every target at\n"
                   "4.3-5 m, h2 trades with r0 (correlation 0.99) and would move r0 by about its own sigma.")});
  out.files.push_back({"validation.yaml",
                       validationManifestYaml(val, "Validation of the calibrated model: planes by seed pixel, known "
                                                   "angles from the scenes' geometry.")});
  return out;
}

}  // namespace rangenav
