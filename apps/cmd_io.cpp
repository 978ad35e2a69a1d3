// simulate, convert and info.
#include <cmath>
#include <iostream>

#include "apps/CliFiles.hpp"
#include "apps/Commands.hpp"
#include "camera/ConversionTable.hpp"
#include "camera/ModelConfig.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Paths.hpp"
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
  c->add_option("--scene", o->scene, "Scene YAML file or built-in scene (calibration-room, flat-target[:Z_M], target-board, validation-boxes)")->required();
  c->add_option("--model", o->model, "Model YAML file or built-in profile (perceptron5000-paper, segcomp-perceptron)")->capture_default_str();
  c->add_option("--as", o->as, "Override the model kind: mirror | orthogonal | azimuth-elevation");
  c->add_option("-o,--out,--output", o->out, "Output range image: .range (USF), .pcd or .pgm (+ .intensity.pgm)")->required();
  c->add_option("--noise-m", o->noise_m, "Gaussian range noise sigma [m]")->capture_default_str();
  c->add_option("--seed", o->seed, "Noise and dropout seed")->capture_default_str();
  c->add_option("--dropout", o->dropout, "Probability that a pixel returns nothing [0, 1]")->capture_default_str();
  c->add_option("--supersample", o->supersample, "Intensity sub-pixel rays per axis (smooth target edges)")->capture_default_str();
  c->add_option("--truth", o->truth, "Ground truth cloud (.pcd organized with NaN; .ply/.xyz: surface points only): true x, y, z [m] and surface label per pixel");
  c->callback([o]() {
    const ScannerModel model(modelWithKind(o->model, o->as));
    const Scene scene = loadScene(o->scene);
    SimOptions so;
    so.noise_m = o->noise_m;
    so.seed = o->seed;
    so.dropout = o->dropout;
    so.intensity_supersample = o->supersample;
    const RangeFormat fmt = rangeFormatFromExtension(o->out);
    CloudWriteOptions truth_options;
    if (!o->truth.empty()) {
      truth_options.format = cloudFormatFromExtension(o->truth);
      if (!truth_options.format) throw InputError(o->truth + ": --truth needs an extension (.pcd, .ply, .xyz or .asc)");
    }
    const SimResult r = simulate(scene, model, so);
    StagedOutputs outs;
    writeRangeImage(outs.stage(o->out), r.image);
    if (fmt == RangeFormat::Pgm) {  // PGM has one channel: intensity goes beside it
      RangeImage inten(r.image.rows, r.image.cols);
      inten.range = r.image.intensity;
      inten.valid.assign(inten.size(), 1);
      writeRangeImage(outs.stage(intensityPgmBeside(o->out)), inten, RangeWriteOptions{std::nullopt});
    }
    if (!o->truth.empty()) writeCloud(outs.stage(o->truth), r.truth_xyz, truth_options, &r.truth_label);
    outs.commit();
    std::cout << "simulated " << scene.name << ": " << r.image.rows << "x" << r.image.cols << ", " << r.valid_pixels
              << " valid pixels (" << r.no_hit_pixels << " no hit, " << r.standoff_pixels << " inside standoff, "
              << r.wrapped_pixels << " wrapped, " << r.dropout_pixels << " dropped) -> " << o->out << "\n";
  });
}

void addConvertCommand(CLI::App& app) {
  struct Opts {
    std::string model, as, in, out, encoding = "binary_compressed", invalid_value, format, invalid;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = app.add_subcommand("convert", "Convert a range image into a calibrated cloud (PCD, PLY or XYZ)");
  c->add_option("--model", o->model, "Model YAML file or built-in profile (perceptron5000-paper, segcomp-perceptron)")->required();
  c->add_option("--as", o->as, "Override the model kind: mirror | orthogonal | azimuth-elevation");
  c->add_option("input", o->in, "Range image (.range USF, .pcd with a range field, .pgm [+ .intensity.pgm]), detected by "
                                "content; - reads standard input")->required();
  c->add_option("-o,--out,--output", o->out,
                "Output cloud, format from the extension: .pcd (pcl::PointXYZI, organized, NaN for invalid pixels), "
                ".ply, .xyz or .asc; - writes standard output (with --format)")->required();
  c->add_option("--format", o->format, "Output format when the name has no extension: pcd | ply | xyz");
  c->add_option("--encoding", o->encoding, "PCD: ascii | binary | binary_compressed; PLY: ascii, else binary")->capture_default_str();
  c->add_option("--invalid", o->invalid, "Invalid points: nan (kept, organized; the PCD default) | drop (the PLY and XYZ default)");
  c->add_option("--invalid-value", o->invalid_value, "Raw value meaning 'no return' in USF/PGM/integer PCD (default 0; 'none')");
  c->callback([o]() {
    CloudWriteOptions wo;
    wo.encoding = pcdEncodingFromString(o->encoding);
    const auto ext = o->out == "-" ? std::nullopt : cloudFormatFromExtension(o->out);
    if (!o->format.empty()) {
      wo.format = cloudFormatFromString(o->format, "--format");
      if (ext && *ext != *wo.format)
        throw InputError("--format " + o->format + " contradicts the extension of " + o->out);
    } else if (ext) {
      wo.format = ext;
    } else {
      throw InputError(o->out + ": cannot tell the output format (give the name an extension .pcd, .ply, .xyz or .asc, or use --format)");
    }
    if (!o->invalid.empty()) wo.invalid = invalidPointsFromString(o->invalid, "--invalid");
    const ScannerModel model(modelWithKind(o->model, o->as));
    RangeReadOptions ro{parseInvalidValue(o->invalid_value)};
    ro.intensity_beside_pgm = true;
    const InputFile in(o->in);
    const RangeImage img = in.read([&](const std::string& path) { return readRangeImage(path, ro); });
    OrganizedCloud cloud;
    try {
      cloud = sharedConversionTable(model.params())->convert(img);  // checks the image size
    } catch (const InputError& e) {
      throw InputError(in.name() + ": " + e.what());
    }
    OutputFile out(o->out);
    const CloudWriteResult w = writeCloud(out.path(), cloud, wo);
    out.commit();
    std::ostream& msg = out.toStdout() ? std::cerr : std::cout;  // standard output holds the cloud
    msg << "converted " << in.name() << " with the " << toString(model.kind()) << " model: " << cloud.validCount()
        << " of " << cloud.size() << " points valid -> " << (out.toStdout() ? "<stdout>" : o->out) << " ("
        << toString(w.format);
    if (w.invalid_dropped > 0) msg << ", " << w.invalid_dropped << " invalid points dropped";
    else if (w.organized) msg << ", organized " << cloud.rows << "x" << cloud.cols << ", invalid points NaN";
    msg << ")\n";
  });
}

void addInfoCommand(CLI::App& app) {
  struct Opts {
    std::vector<std::string> files;
    std::string invalid;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = app.add_subcommand("info", "Print a JSON description of range images or clouds");
  c->add_option("files", o->files,
                "Range images or clouds (USF, PGM, PCD, PLY, XYZ; - reads standard input). One file: one JSON object; "
                "several: a JSON array with one object per file, in the order given")
      ->required();
  c->add_option("--invalid-value", o->invalid, "Raw value meaning 'no return' in USF/PGM/integer PCD (default 0; 'none')");
  c->callback([o]() {
    RangeReadOptions ro{parseInvalidValue(o->invalid)};
    ro.intensity_beside_pgm = true;
    std::string text;
    for (std::size_t k = 0; k < o->files.size(); ++k) {
      const InputFile in(o->files[k]);
      const std::string one = in.read([&](const std::string& path) { return describeFile(path, ro, in.name()); });
      if (o->files.size() == 1) {
        text = one;
        break;
      }
      std::string indented;  // each object indented by two more spaces inside the array
      for (char ch : one) {
        indented += ch;
        if (ch == '\n') indented += "  ";
      }
      text += (k == 0 ? "[\n  " : ",\n  ") + indented;
    }
    if (o->files.size() > 1) text += "\n]";
    std::cout << text << "\n";
  });
}

}  // namespace rangenav::cli
