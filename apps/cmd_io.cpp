// simulate, convert and info.
#include <cmath>
#include <iostream>

#include "apps/CliFiles.hpp"
#include "apps/Commands.hpp"
#include "apps/Console.hpp"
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
    ResultJson j;
    j["scene"] = scene.name;
    j["rows"] = r.image.rows;
    j["cols"] = r.image.cols;
    j["valid_pixels"] = r.valid_pixels;
    j["no_hit_pixels"] = r.no_hit_pixels;
    j["standoff_pixels"] = r.standoff_pixels;
    j["wrapped_pixels"] = r.wrapped_pixels;
    j["dropout_pixels"] = r.dropout_pixels;
    j["outputs"] = {o->out};
    if (fmt == RangeFormat::Pgm) j["outputs"].push_back(intensityPgmBeside(o->out));
    if (!o->truth.empty()) j["outputs"].push_back(o->truth);
    printResult(j, [](const ResultJson& j) {
      return "simulated " + j["scene"].get<std::string>() + ": " + j["rows"].dump() + "x" + j["cols"].dump() + ", " +
             j["valid_pixels"].dump() + " valid pixels (" + j["no_hit_pixels"].dump() + " no hit, " +
             j["standoff_pixels"].dump() + " inside standoff, " + j["wrapped_pixels"].dump() + " wrapped, " +
             j["dropout_pixels"].dump() + " dropped) -> " + j["outputs"][0].get<std::string>() + "\n";
    });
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
    ResultJson j;
    j["input"] = in.name();
    j["model"] = toString(model.kind());
    j["valid_points"] = cloud.validCount();
    j["points"] = cloud.size();
    j["output"] = out.toStdout() ? "-" : o->out;
    j["format"] = toString(w.format);
    j["organized"] = w.organized;
    j["rows"] = cloud.rows;
    j["cols"] = cloud.cols;
    j["invalid_dropped"] = w.invalid_dropped;
    const ResultText text = [](const ResultJson& j) {
      const std::string output = j["output"].get<std::string>();
      std::string t = "converted " + j["input"].get<std::string>() + " with the " + j["model"].get<std::string>() +
                      " model: " + j["valid_points"].dump() + " of " + j["points"].dump() + " points valid -> " +
                      (output == "-" ? "<stdout>" : output) + " (" + j["format"].get<std::string>();
      if (j["invalid_dropped"].get<std::size_t>() > 0) t += ", " + j["invalid_dropped"].dump() + " invalid points dropped";
      else if (j["organized"].get<bool>()) t += ", organized " + j["rows"].dump() + "x" + j["cols"].dump() + ", invalid points NaN";
      return t + ")\n";
    };
    if (out.toStdout()) printResultToStderr(j, text);  // standard output holds the cloud
    else printResult(j, text);
  });
}

void addInfoCommand(CLI::App& app) {
  struct Opts {
    std::vector<std::string> files;
    std::string invalid;
    bool stats = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = app.add_subcommand("info", "Print a JSON description of range images or clouds");
  c->add_option("files", o->files,
                "Range images or clouds (USF, PGM, PCD, PLY, XYZ; - reads standard input). One file: one JSON object; "
                "several: a JSON array with one object per file, in the order given")
      ->required();
  c->add_option("--invalid-value", o->invalid, "Raw value meaning 'no return' in USF/PGM/integer PCD (default 0; 'none')");
  c->add_flag("--stats", o->stats,
              "Add per-field statistics: count, invalid (NaN, or pixels without a return), min, max, mean; range "
              "images: range [raw units], intensity; clouds: x, y, z [m], intensity");
  c->callback([o]() {
    RangeReadOptions ro{parseInvalidValue(o->invalid)};
    ro.intensity_beside_pgm = true;
    std::string text;
    for (std::size_t k = 0; k < o->files.size(); ++k) {
      const InputFile in(o->files[k]);
      const std::string one = in.read([&](const std::string& path) { return describeFile(path, ro, in.name(), o->stats); });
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
