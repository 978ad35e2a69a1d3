// simulate, convert and info.
#include <cmath>
#include <iostream>

#include "apps/Commands.hpp"
#include "camera/ConversionTable.hpp"
#include "camera/ModelConfig.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "io/CloudIO.hpp"
#include "io/RangeIO.hpp"
#include "sim/Scene.hpp"
#include "sim/Simulator.hpp"

namespace rangenav::cli {

std::optional<double> parseInvalidValue(const std::string& text) {
  if (text.empty()) return 0.0;
  if (text == "none") return std::nullopt;
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used != text.size() || !std::isfinite(v)) throw std::invalid_argument(text);
    return v;
  } catch (const std::exception&) {
    throw InputError("--invalid-value: expected a number or 'none', got '" + text + "'");
  }
}

std::string stemOf(const std::string& path) {
  const auto dot = path.find_last_of('.');
  const auto slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return path;
  return path.substr(0, dot);
}

namespace {

ScannerParams modelWithKind(const std::string& model, const std::string& as) {
  ScannerParams p = loadModel(model);
  if (!as.empty()) p.model = modelKindFromString(as, "--as");
  return p;
}

}  // namespace

void addSimulateCommand(CLI::App& app) {
  struct Opts {
    std::string scene, model = "perceptron5000-paper", as, out, truth;
    double noise_m = 0.0, dropout = 0.0;
    std::uint64_t seed = 1;
    int supersample = 1;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = app.add_subcommand("simulate", "Simulate a range image of a scene through a scanner model");
  c->add_option("--scene", o->scene, "Scene YAML file or built-in scene (calibration-room, flat-target[:Z_M], target-board)")->required();
  c->add_option("--model", o->model, "Model YAML file or built-in profile (perceptron5000-paper, segcomp-perceptron)")->capture_default_str();
  c->add_option("--as", o->as, "Override the model kind: mirror | orthogonal | azimuth-elevation");
  c->add_option("-o,--output", o->out, "Output range image: .range (USF), .pcd or .pgm (+ .intensity.pgm)")->required();
  c->add_option("--noise-m", o->noise_m, "Gaussian range noise sigma [m]")->capture_default_str();
  c->add_option("--seed", o->seed, "Noise and dropout seed")->capture_default_str();
  c->add_option("--dropout", o->dropout, "Probability that a pixel returns nothing [0, 1]")->capture_default_str();
  c->add_option("--supersample", o->supersample, "Intensity sub-pixel rays per axis (smooth target edges)")->capture_default_str();
  c->add_option("--truth", o->truth, "Ground truth PCD: true x, y, z [m] and surface label per pixel");
  c->callback([o]() {
    const ScannerModel model(modelWithKind(o->model, o->as));
    const Scene scene = loadScene(o->scene);
    SimOptions so;
    so.noise_m = o->noise_m;
    so.seed = o->seed;
    so.dropout = o->dropout;
    so.intensity_supersample = o->supersample;
    const RangeFormat fmt = rangeFormatFromExtension(o->out);
    const SimResult r = simulate(scene, model, so);
    StagedOutputs outs;
    writeRangeImage(outs.stage(o->out), r.image);
    if (fmt == RangeFormat::Pgm) {  // PGM has one channel: intensity goes beside it
      RangeImage inten(r.image.rows, r.image.cols);
      inten.range = r.image.intensity;
      inten.valid.assign(inten.size(), 1);
      writeRangeImage(outs.stage(stemOf(o->out) + ".intensity.pgm"), inten, RangeWriteOptions{std::nullopt});
    }
    if (!o->truth.empty()) writeTruthPcd(outs.stage(o->truth), r.truth_xyz, r.truth_label);
    outs.commit();
    std::cout << "simulated " << scene.name << ": " << r.image.rows << "x" << r.image.cols << ", " << r.valid_pixels
              << " valid pixels (" << r.no_hit_pixels << " no hit, " << r.standoff_pixels << " inside standoff, "
              << r.wrapped_pixels << " wrapped, " << r.dropout_pixels << " dropped) -> " << o->out << "\n";
  });
}

void addConvertCommand(CLI::App& app) {
  struct Opts {
    std::string model, as, in, out, encoding = "binary_compressed", invalid;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = app.add_subcommand("convert", "Convert a range image into a calibrated organized cloud (PCD)");
  c->add_option("--model", o->model, "Model YAML file or built-in profile (perceptron5000-paper, segcomp-perceptron)")->required();
  c->add_option("--as", o->as, "Override the model kind: mirror | orthogonal | azimuth-elevation");
  c->add_option("input", o->in, "Range image (.range USF, .pcd with a range field, .pgm), detected by content")->required();
  c->add_option("-o,--output", o->out, "Output cloud (.pcd, pcl::PointXYZI, organized, NaN for invalid pixels)")->required();
  c->add_option("--encoding", o->encoding, "PCD encoding: ascii | binary | binary_compressed")->capture_default_str();
  c->add_option("--invalid-value", o->invalid, "Raw value meaning 'no return' in USF/PGM/integer PCD (default 0; 'none')");
  c->callback([o]() {
    const PcdEncoding enc = pcdEncodingFromString(o->encoding);
    const ScannerModel model(modelWithKind(o->model, o->as));
    const RangeImage img = readRangeImage(o->in, RangeReadOptions{parseInvalidValue(o->invalid)});
    if (img.rows != model.params().rows || img.cols != model.params().cols)
      throw InputError(o->in + ": image is " + std::to_string(img.rows) + "x" + std::to_string(img.cols) +
                       " (rows x cols) but the model expects " + std::to_string(model.params().rows) + "x" +
                       std::to_string(model.params().cols));
    const ConversionTable lut(model);
    const OrganizedCloud cloud = lut.convert(img);
    writeCloudPcd(o->out, cloud, enc);
    std::cout << "converted " << o->in << " with the " << toString(model.kind()) << " model: " << cloud.validCount()
              << " of " << cloud.size() << " points valid -> " << o->out << "\n";
  });
}

void addInfoCommand(CLI::App& app) {
  struct Opts {
    std::string file, invalid;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = app.add_subcommand("info", "Print a JSON description of a range image or cloud");
  c->add_option("file", o->file, "Range image or cloud")->required();
  c->add_option("--invalid-value", o->invalid, "Raw value meaning 'no return' in USF/PGM/integer PCD (default 0; 'none')");
  c->callback([o]() { std::cout << describeFile(o->file, RangeReadOptions{parseInvalidValue(o->invalid)}) << "\n"; });
}

}  // namespace rangenav::cli
