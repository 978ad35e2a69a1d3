// render: a headless PNG snapshot of a cloud, truth or range image file (VTK, offscreen).
#include <nlohmann/json.hpp>

#include <cmath>
#include <iostream>

#include "apps/CliFiles.hpp"
#include "apps/Commands.hpp"
#include "camera/ConversionTable.hpp"
#include "camera/ModelConfig.hpp"
#include "core/Error.hpp"
#include "core/Geometry.hpp"
#include "io/CloudIO.hpp"
#include "io/RangeIO.hpp"
#include "viz/Render.hpp"

namespace rangenav::cli {
namespace {

/// "WxH" -> (W, H); InputError otherwise.
std::pair<int, int> parseSize(const std::string& text) {
  const auto x = text.find('x');
  try {
    if (x == std::string::npos) throw std::invalid_argument(text);
    std::size_t a = 0, b = 0;
    const int w = std::stoi(text.substr(0, x), &a);
    const int h = std::stoi(text.substr(x + 1), &b);
    if (a != x || b != text.size() - x - 1) throw std::invalid_argument(text);
    return {w, h};
  } catch (const std::exception&) {
    throw InputError("--size: expected WIDTHxHEIGHT in pixels (e.g. 1024x768), got '" + text + "'");
  }
}

bool endsWithPng(const std::string& path) {
  if (path.size() < 4) return false;
  std::string ext = path.substr(path.size() - 4);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".png";
}

/// Distance of every finite point to the least-squares plane through all of them [m] (NaN elsewhere).
std::vector<float> planeResidual(const OrganizedCloud& cloud, const std::string& file) {
  std::vector<Eigen::Vector3d> pts;
  for (const auto& p : cloud.points)
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) pts.emplace_back(p.x, p.y, p.z);
  if (pts.size() < 3) throw InputError(file + ": --color residual needs at least three finite points");
  const Plane plane = fitPlaneLeastSquares(pts);
  std::vector<float> r(cloud.size(), NAN);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.points[i];
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))
      r[i] = static_cast<float>(plane.distance(Eigen::Vector3d(p.x, p.y, p.z)));
  }
  return r;
}

}  // namespace

void addRenderCommand(CLI::App& app) {
  struct Opts {
    std::string in, out, color = "height", view = "iso", size = "1024x768", model = "perceptron5000-paper", as,
                title, invalid;
    float point_size = 2;
    bool no_colour_bar = false, no_scale_bar = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = app.add_subcommand("render", "Render a cloud, truth or range image file to a PNG (headless VTK)");
  c->add_option("input", o->in,
                "Cloud (PCD, PLY or XYZ: x y z [intensity] [label] [rgb]), truth PCD, or range image (projected with "
                "--model); - reads standard input")
      ->required();
  c->add_option("-o,--out,--output", o->out, "Output PNG")->required();
  c->add_option("--color", o->color,
                "height | intensity | label (the PCD's label field) | residual (to the least-squares plane of all points) | rgb")
      ->capture_default_str();
  c->add_option("--view", o->view, "front | top | iso | sensor (from the scanner origin with the model's FOV)")
      ->capture_default_str();
  c->add_option("--size", o->size, "Image size WIDTHxHEIGHT [px]")->capture_default_str();
  c->add_option("--model", o->model, "Model YAML file or profile: projects range images; its V sets the sensor view")
      ->capture_default_str();
  c->add_option("--as", o->as, "Override the model kind: mirror | orthogonal | azimuth-elevation");
  c->add_option("--invalid-value", o->invalid, "Raw value meaning 'no return' in range images (default 0; 'none')");
  c->add_option("--title", o->title, "Title drawn at the top");
  c->add_option("--point-size", o->point_size, "Point size [px]")->capture_default_str();
  c->add_flag("--no-colour-bar", o->no_colour_bar, "Leave out the colour bar");
  c->add_flag("--no-scale-bar", o->no_scale_bar, "Leave out the scale bar");
  c->callback([o]() {
    if (!endsWithPng(o->out)) throw InputError(o->out + ": the output must be a .png file");
    viz::RenderOptions ro;
    std::tie(ro.width, ro.height) = parseSize(o->size);
    ro.color = viz::colorByFromString(o->color, "--color");
    ro.view = viz::viewFromString(o->view, "--view");
    ro.title = o->title;
    ro.point_size = o->point_size;
    ro.colour_bar = !o->no_colour_bar;
    ro.scale_bar = !o->no_scale_bar;
    ScannerParams params = loadModel(o->model);
    if (!o->as.empty()) params.model = modelKindFromString(o->as, "--as");
    ro.sensor_v_fov_rad = params.v_fov_rad;

    RangeReadOptions read_options{parseInvalidValue(o->invalid)};
    read_options.intensity_beside_pgm = true;
    const InputFile in(o->in);
    CloudFileData file;
    in.read([&](const std::string& path) {
      if (probeFile(path).kind == FileProbe::Kind::RangeImage) {  // the header tells the kind
        const RangeImage img = readRangeImage(path, read_options);
        try {
          file.cloud = sharedConversionTable(params)->convert(img);  // checks the image size
        } catch (const InputError& e) {
          throw InputError(path + ": " + e.what());
        }
        file.has_intensity = img.hasIntensity();
      } else {
        file = readCloudFile(path, CloudReadOptions{true});
      }
    });
    std::vector<viz::Rgb8> rgb;
    if (file.rgb)
      for (std::uint32_t v : *file.rgb)
        rgb.push_back({static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 8), static_cast<std::uint8_t>(v)});
    std::vector<float> residual;
    if (ro.color == viz::ColorBy::Label && !file.label)
      throw InputError(o->in + ": --color label needs a 'label' field (a truth or segmented PCD)");
    if (ro.color == viz::ColorBy::Rgb && !file.rgb)
      throw InputError(o->in + ": --color rgb needs an 'rgb' or 'rgba' field");
    if (ro.color == viz::ColorBy::Intensity && !file.has_intensity)
      throw InputError(o->in + ": --color intensity needs intensities (the file has none)");
    if (ro.color == viz::ColorBy::Residual) residual = planeResidual(file.cloud, o->in);
    viz::renderCloud(file.cloud, ro, o->out, file.label ? &*file.label : nullptr,
                     residual.empty() ? nullptr : &residual, file.rgb ? &rgb : nullptr);
    std::cout << "rendered " << file.cloud.validCount() << " points of " << in.name() << " (" << o->color << ", "
              << o->view << " view) -> " << o->out << " (" << ro.width << "x" << ro.height << ")\n";
  });
}

}  // namespace rangenav::cli
