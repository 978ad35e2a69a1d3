// calibrate targets: sub-pixel target centres from the intensity image (the paper's future work, §2.3.2).
#include <algorithm>
#include <cstdio>
#include <memory>

#include "apps/Commands.hpp"
#include "apps/Console.hpp"
#include "calibration/Manifest.hpp"
#include "calibration/TargetRefinement.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Paths.hpp"
#include "io/RangeIO.hpp"

namespace rangenav::cli {

namespace {

bool endsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

/// The intensity channel of a range image: USF words (upper bits), the PCD `intensity` field,
/// or for PGM the companion `<stem>.intensity.pgm` (or that file itself).
IntensityImage loadIntensity(const std::string& path) {
  requireRegularFile(path);
  IntensityImage out;
  if (detectRangeFormat(path) == RangeFormat::Pgm) {
    std::string file = path;
    if (!endsWith(path, ".intensity.pgm")) {
      file = withoutExtension(path) + ".intensity.pgm";
      try {
        requireRegularFile(file);
      } catch (const InputError&) {
        throw InputError(path + ": a PGM range image has no intensity channel; expected it beside it in " + file);
      }
    }
    const RangeImage inten = readRangeImage(file, RangeReadOptions{std::nullopt});
    if (file != path) {  // the companion must match the range image it stands beside
      const RangeImage range = readRangeImage(path);
      if (inten.rows != range.rows || inten.cols != range.cols)
        throw InputError(file + ": intensity image of " + std::to_string(inten.rows) + "x" +
                         std::to_string(inten.cols) + " pixels beside a " + std::to_string(range.rows) + "x" +
                         std::to_string(range.cols) + " range image " + path);
    }
    out.rows = inten.rows;
    out.cols = inten.cols;
    out.value = inten.range;
    return out;
  }
  const RangeImage img = readRangeImage(path);
  if (!img.hasIntensity())
    throw InputError(path + ": the image has no intensity channel (expected a PCD `intensity` field or USF words)");
  out.rows = img.rows;
  out.cols = img.cols;
  out.value = img.intensity;
  return out;
}

}  // namespace

void addCalibrateTargetsCommand(CLI::App& calibrate) {
  struct Opts {
    std::string image, approx, out, survey, report, method = toString(TargetRefineOptions{}.method);
    int window_px = TargetRefineOptions{}.window_px;
    int min_targets = 3;
    double saturation = TargetRefineOptions{}.saturation_level;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = calibrate.add_subcommand(
      "targets", "Sub-pixel target centres from the intensity image (the targets file `calibrate fov` reads)");
  c->add_option("--image", o->image, "Range image with intensity: .range (USF), .pcd (intensity field), .pgm (+ .intensity.pgm)")
      ->required();
  c->add_option("--approx", o->approx, "Approximate pixel positions CSV: id,row,col (within ~2 px)")->required();
  c->add_option("-o,--out,--output", o->out,
                "Output CSV: id,x_m,y_m,z_m,row,col with --survey, else id,row,col,sigma_px,peak,background")
      ->required();
  c->add_option("--survey", o->survey, "Surveyed positions CSV: id,x_m,y_m,z_m (scanner frame); joined by id");
  c->add_option("--method", o->method, "centroid | gaussian")->capture_default_str();
  c->add_option("--window-px", o->window_px, "Side of the square window around each target [px], odd")
      ->capture_default_str();
  c->add_option("--saturation", o->saturation, "Intensity at or above which a pixel is saturated")->capture_default_str();
  c->add_option("--report", o->report, "Also write the step report (JSON): refined centres and the targets left out");
  c->add_option("--min-targets", o->min_targets,
                "Fail when fewer targets than this are located (a target the image cannot locate is left out)")
      ->capture_default_str();
  c->callback([o] {
    TargetRefineOptions opts;
    opts.method = targetMethodFromString(o->method, "--method");
    opts.window_px = o->window_px;
    opts.saturation_level = o->saturation;
    try {
      validate(opts);
    } catch (const ConfigError& e) {
      throw InputError(std::string("--window-px/--saturation: ") + e.what());
    }
    const std::vector<ApproxTarget> approx = parseApproxCsv(readFile(o->approx), o->approx);
    std::vector<SurveyPoint> survey;
    if (!o->survey.empty()) survey = parseSurveyCsv(readFile(o->survey), o->survey);
    const IntensityImage image = loadIntensity(o->image);
    if (o->min_targets < 1) throw InputError("--min-targets: expected >= 1, got " + std::to_string(o->min_targets));
    const TargetRefinementResult result =
        refineTargets(image, approx, opts, o->approx, static_cast<std::size_t>(o->min_targets));
    const std::vector<RefinedTarget>& refined = result.refined;
    std::string text;
    if (!o->survey.empty())
      text = targetsCsvText(joinWithSurvey(refined, approx, o->approx, survey, o->survey), false);
    else
      text = refinedTargetsCsvText(refined);
    text += skippedTargetsCsvComment(result.skipped);
    StagedOutputs outs;
    writeFileAtomically(outs.stage(o->out), text);
    if (!o->report.empty()) writeFileAtomically(outs.stage(o->report), targetRefinementJson(result, opts));
    outs.commit();
    double worst = 0, shift = 0;
    std::string worst_id;
    for (const RefinedTarget& t : refined) {
      if (t.sigma_px >= worst) {
        worst = t.sigma_px;
        worst_id = t.id;
      }
      shift = std::max(shift, t.shift_px);
    }
    ResultJson j;
    j["located"] = refined.size();
    j["approximate"] = approx.size();
    j["method"] = toString(opts.method);
    j["window_px"] = opts.window_px;
    j["largest_sigma_px"] = numOrNull(worst);
    j["largest_sigma_id"] = worst_id;
    j["largest_shift_px"] = numOrNull(shift);
    j["outputs"] = {o->out};
    if (!o->report.empty()) j["outputs"].push_back(o->report);
    j["left_out"] = ResultJson::array();
    for (const SkippedTarget& t : result.skipped) j["left_out"].push_back(t.reason);
    printResult(j, [](const ResultJson& j) {
      std::string outputs;
      for (const ResultJson& f : j["outputs"]) outputs += (outputs.empty() ? "" : ", ") + f.get<std::string>();
      std::string t = strf("calibrate targets: %zu of %zu targets located (%s, %d px window), largest sigma %.4f px (%s), "
                           "largest shift from the approximate position %.2f px -> %s\n",
                           j["located"].get<std::size_t>(), j["approximate"].get<std::size_t>(),
                           j["method"].get<std::string>().c_str(), j["window_px"].get<int>(), num(j["largest_sigma_px"]),
                           j["largest_sigma_id"].get<std::string>().c_str(), num(j["largest_shift_px"]), outputs.c_str());
      for (const ResultJson& r : j["left_out"]) t += "  left out: " + r.get<std::string>() + "\n";
      return t;
    });
  });
}

}  // namespace rangenav::cli
