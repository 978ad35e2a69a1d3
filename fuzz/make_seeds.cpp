// Writes the seed corpus of every fuzz target with rangenav's own writers (small valid inputs):
//   fuzz_make_seeds <source dir> <corpus dir>
// The corpus is committed in fuzz/corpus/<target>/; run this again (`make fuzz-seeds`) after a
// format changes. Pipelines, worlds and manifests come from configs/ and the documented examples.
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <dirent.h>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "calibration/Manifest.hpp"
#include "camera/ModelConfig.hpp"
#include "core/AtomicFile.hpp"
#include "core/RangeImage.hpp"
#include "io/CloudIO.hpp"
#include "io/RangeIO.hpp"
#include "mapping/Grid2D.hpp"
#include "mapping/MapIO.hpp"
#include "sim/Scene.hpp"

using namespace rangenav;

namespace {

std::string corpus;

std::string dirFor(const std::string& target) {
  const std::string d = corpus + "/" + target;
  ::mkdir(corpus.c_str(), 0755);
  ::mkdir(d.c_str(), 0755);
  return d;
}

void put(const std::string& target, const std::string& name, const std::string& bytes) {
  writeFileAtomically(dirFor(target) + "/" + name, bytes);
}

/// A small image with a gradient, a few invalid pixels and intensities.
RangeImage smallImage(int rows, int cols, double max_range) {
  RangeImage im(rows, cols);
  im.intensity.assign(im.size(), 0.0);
  for (std::size_t i = 0; i < im.size(); ++i) {
    im.range[i] = std::fmod(37.0 * static_cast<double>(i) + 100.0, max_range);
    im.valid[i] = i % 5 == 3 ? 0 : 1;
    im.intensity[i] = static_cast<double>((i * 13) % 200);
  }
  return im;
}

OrganizedCloud smallCloud(int rows, int cols) {
  OrganizedCloud c;
  c.rows = rows;
  c.cols = cols;
  for (int i = 0; i < rows * cols; ++i)
    c.points.push_back(i % 4 == 1 ? CloudPoint{NAN, NAN, NAN, 0.0f}
                                  : CloudPoint{0.1f * i, -0.05f * i, 1.0f + 0.01f * i, 0.5f});
  return c;
}

Grid2D smallGrid() {
  Grid2D g(8, 6, 0.25, Cell::Empty);
  for (int c = 0; c < 8; ++c) g.at(c, 0) = g.at(c, 5) = Cell::Occupied;
  g.at(3, 2) = g.at(3, 3) = Cell::Occupied;
  g.at(6, 4) = Cell::Unknown;
  return g;
}

/// Writes with `write(path)` into a scratch file and returns its bytes.
template <typename Write>
std::string bytesOf(const std::string& ext, Write&& write) {
  const std::string tmp = corpus + "/.seed" + ext;
  write(tmp);
  const std::string b = readFile(tmp);
  std::remove(tmp.c_str());
  return b;
}

void copyFolder(const std::string& from, const std::string& target, const std::string& suffix) {
  DIR* d = ::opendir(from.c_str());
  if (!d) return;
  while (const dirent* e = ::readdir(d)) {
    const std::string n = e->d_name;
    if (n.size() > suffix.size() && n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0)
      put(target, n, readFile(from + "/" + n));
  }
  ::closedir(d);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: fuzz_make_seeds <source dir> <corpus dir>\n";
    return 2;
  }
  const std::string src = argv[1];
  corpus = argv[2];
  try {
    // Range images.
    const RangeImage im = smallImage(4, 5, 4095);
    put("fuzz_usf", "small.range", bytesOf(".range", [&](const std::string& p) { writeUsf(p, im); }));
    put("fuzz_usf", "one.range", bytesOf(".range", [&](const std::string& p) { writeUsf(p, smallImage(1, 1, 4095)); }));
    put("fuzz_pgm", "small8.pgm", bytesOf(".pgm", [&](const std::string& p) { writePgm(p, smallImage(3, 4, 250)); }));
    put("fuzz_pgm", "small16.pgm", bytesOf(".pgm", [&](const std::string& p) { writePgm(p, smallImage(3, 4, 4095)); }));
    put("fuzz_pgm", "map-ascii.pgm", encodePgm(pgmFromGrid(smallGrid()), true));
    for (const auto& [name, encoding] : {std::pair{"ascii", PcdEncoding::Ascii}, std::pair{"binary", PcdEncoding::Binary},
                                         std::pair{"binary_compressed", PcdEncoding::BinaryCompressed}}) {
      const PcdEncoding enc = encoding;  // a structured binding cannot be captured before C++20
      RangeWriteOptions o;
      o.encoding = enc;
      const std::string n = name;
      put("fuzz_pcd", "range-" + n + ".pcd", bytesOf(".pcd", [&](const std::string& p) { writeRangePcd(p, im, o); }));
      put("fuzz_pcd", "cloud-" + n + ".pcd", bytesOf(".pcd", [&](const std::string& p) { writeCloudPcd(p, smallCloud(3, 4), enc); }));
      put("fuzz_pcd", "truth-" + n + ".pcd", bytesOf(".pcd", [&](const std::string& p) {
            writeTruthPcd(p, smallCloud(2, 3), std::vector<std::uint32_t>{0, 1, 2, 3, 4, 5}, enc);
          }));
    }
    // Models: every built-in profile as the model writer writes it.
    for (const std::string& n : profileNames()) put("fuzz_model_yaml", n + ".yaml", modelToYaml(profile(n)));
    // Pipelines: the shipped examples.
    copyFolder(src + "/configs/pipelines", "fuzz_pipeline_yaml", ".yaml");
    // Targets CSV, with and without measured ranges.
    std::vector<FovTarget> targets(3);
    for (int i = 0; i < 3; ++i) {
      targets[i].id = "t" + std::to_string(i);
      targets[i].position_m = Eigen::Vector3d(-0.3 + 0.3 * i, 0.1 * i, 2.0 + 0.25 * i);
      targets[i].row = 100.5 + 40 * i;
      targets[i].col = 200.25 + 30 * i;
      targets[i].range_units = 900 + 10 * i;
    }
    put("fuzz_target_csv", "targets.csv", targetsCsvText(targets, false));
    put("fuzz_target_csv", "targets-ranges.csv", targetsCsvText(targets, true));
    // Manifests: the documented examples (calibration/Manifest.hpp).
    put("fuzz_calibration_manifest", "calibration.yaml",
        "model: perceptron5000-paper\n"
        "images:\n"
        "  - {file: planes/plane_01_a.pcd, z_m: 1.60}\n"
        "  - {file: planes/plane_02_a.pcd, z_m: 2.10}\n"
        "  - {file: planes/plane_03_a.pcd, z_m: 2.60}\n"
        "targets: targets/targets.csv\n"
        "window_px: 7\npixel_sigma_px: 0.1\nsurvey_sigma_m: 0.001\nrange_sigma_m: 0.002\n"
        "plane_distance_sigma_m: 0.001\nsamples_per_plane: 300\nhold: [h1, theta]\nrange_report: range.json\n");
    put("fuzz_validation_manifest", "validation.yaml",
        "start_model: perceptron5000-paper\n"
        "reports: {range: range.json, fov: fov.json, refine: refine.json}\n"
        "thresholds: {plane_rms_m: 0.004, angle_error_deg: 0.5, target_rms_px: 0.5, range_rms_units: 1.0}\n"
        "plane_extraction: {distance_threshold_m: 0.012, min_points: 400}\n"
        "targets: targets/targets.csv\n"
        "images:\n"
        "  - file: validation/room.range\n"
        "    planes:\n"
        "      - {id: floor, pixel: [470, 256]}\n"
        "      - {id: back-wall, pixel: [200, 256]}\n"
        "    angles:\n"
        "      - {a: floor, b: back-wall, known_deg: 90}\n"
        "  - {file: validation/other.range, planes: auto}\n");
    // Scenes: the built-in ones.
    for (const std::string& n : builtinSceneNames()) put("fuzz_scene_yaml", n + ".yaml", builtinSceneYaml(n));
    // Worlds: world files naming the fuzzer's scene (room.scene.yaml), and a scene as a world.
    put("fuzz_world_yaml", "world.yaml",
        "name: room\nworld: room.scene.yaml\nstart_m: [0.5, 0.5]\ngoal_m: [2.5, 2.5]\nstart_yaw_deg: 45\n"
        "map_cell_m: 0.25\nwall_height_m: 1.5\ndescription: a room\n");
    put("fuzz_world_yaml", "scene-world.yaml", readFile(src + "/configs/worlds/corner.scene.yaml"));
    // ROS map: the YAML and the PGM map_saver would write, joined by the fuzzer's marker line.
    {
      const std::string dir = corpus + "/.rosmap";
      ::mkdir(dir.c_str(), 0755);
      writeRosMap(dir + "/map.yaml", smallGrid(), 0.0, "map.pgm");
      put("fuzz_ros_map", "map.yaml+pgm", readFile(dir + "/map.yaml") + "--- pgm ---\n" + readFile(dir + "/map.pgm"));
      writeRosMap(dir + "/map.yaml", smallGrid(), 0.0, "map.pgm", true);
      put("fuzz_ros_map", "map-ascii.yaml+pgm", readFile(dir + "/map.yaml") + "--- pgm ---\n" + readFile(dir + "/map.pgm"));
      std::remove((dir + "/map.yaml").c_str());
      std::remove((dir + "/map.pgm").c_str());
      ::rmdir(dir.c_str());
    }
    // MovingAI map.
    put("fuzz_movingai_map", "small.map", bytesOf(".map", [&](const std::string& p) { writeMovingAiMap(p, smallGrid()); }));
  } catch (const std::exception& e) {
    std::cerr << "fuzz_make_seeds: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
