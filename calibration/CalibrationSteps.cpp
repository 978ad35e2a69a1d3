// The manifest-driven calibration steps: range (alternating with FOV) and the joint refinement.
#include "calibration/CalibrationSteps.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "camera/ModelConfig.hpp"
#include "calibration/Report.hpp"
#include "core/Paths.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"

namespace rangenav {

namespace {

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

}  // namespace

RangeStepResult runRangeStep(const CalibrationManifest& m, const ManifestImageReader& read) {
  const ScannerParams start = loadModelAt(m.model, m.model_place);
  if (m.images.empty())
    throw DegenerateError(m.path + ": degenerate data: no plane images (calibrate range needs images at 3 or more "
                                   "distances)");
  // Plane positions: images with equal z_m.
  std::vector<RangeImageSet> sets;
  std::map<double, std::size_t> set_of;
  for (const ManifestImage& im : m.images) {
    if (!std::isfinite(im.z_m)) throw ConfigError(im.place + ": image " + im.file + " has no z_m (its measured distance [m])");
    auto it = set_of.find(im.z_m);
    if (it == set_of.end()) {
      it = set_of.emplace(im.z_m, sets.size()).first;
      sets.push_back({});
      sets.back().distance_m = im.z_m;
    }
    sets[it->second].images.push_back(read(im.file, im.place, start));
    sets[it->second].names.push_back(im.file);
  }
  std::vector<std::string> names;
  for (const RangeImageSet& s : sets)
    for (const std::string& n : s.names) names.push_back(n);
  RangeCalibrationOptions ro;
  ro.window = m.window_px;
  ro.fit.distance_sigma_m = m.plane_distance_sigma_m;

  RangeStepResult out;
  out.images = m.images.size();
  out.distances = sets.size();
  if (!m.targets.empty()) {
    const TargetsCsv t = loadTargetsFor(m.targets, start);
    AlternatingOptions ao;
    ao.range = ro;
    const AlternatingResult a = degenerateIn(m.path, [&] { return calibrateAlternating(sets, t.targets, start, ao); });
    out.targets = t.targets.size();
    out.range = a.range;
    out.params = a.params;
    out.report_json = rangeReportJson(a.range, names, &a);
    out.sigmas = {{"r0", a.range.fit.standoff_sigma_units}, {"delta", a.range.fit.range_unit_sigma_m},
                  {"H", rad2deg(a.fov.h_fov_sigma)},        {"V", rad2deg(a.fov.v_fov_sigma)},
                  {"H0", rad2deg(a.fov.h_offset_sigma)},    {"V0", rad2deg(a.fov.v_offset_sigma)}};
    out.alternation = a;
  } else {
    out.range = degenerateIn(m.path, [&] { return calibrateRange(sets, start, ro); });
    out.params = out.range.params;
    out.report_json = rangeReportJson(out.range, names, nullptr);
    out.sigmas = {{"r0", out.range.fit.standoff_sigma_units}, {"delta", out.range.fit.range_unit_sigma_m}};
  }
  return out;
}

RefineStepResult runRefineStep(const CalibrationManifest& m, const ManifestImageReader& read) {
  const ScannerParams start = loadModelAt(m.model, m.model_place);
  RefineStepResult out;
  std::vector<FovTarget> targets;
  if (!m.targets.empty()) targets = loadTargetsFor(m.targets, start).targets;
  std::vector<PlaneObservation> planes;
  for (const ManifestImage& im : m.images) {
    PlaneObservation po;
    po.name = im.file;
    po.image = read(im.file, im.place, start);
    po.distance_m = im.z_m;
    planes.push_back(std::move(po));
  }
  // Measured distances only where the range step trusted them: an inlier distance, and an image
  // whose centre median agrees with that distance's most consistent median within 2 units.
  out.range_report = !m.range_report.empty();
  if (out.range_report) {
    try {
      const nlohmann::json rr = nlohmann::json::parse(readFile(m.range_report));
      std::map<double, std::pair<bool, double>> row_of;  // distance -> (inlier, median)
      for (const auto& r : rr.at("fit").at("table"))
        row_of[r.at("distance_m").get<double>()] = {r.at("inlier").get<bool>(), r.at("range_units").get<double>()};
      std::map<std::string, double> median_of;
      for (const auto& s : rr.at("samples"))
        median_of[baseName(s.at("image").get<std::string>())] = s.at("centre_median_units").get<double>();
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
  for (const PlaneObservation& po : planes) out.distances_used += std::isfinite(po.distance_m);
  for (const ManifestImage& im : m.images) out.distances_given += std::isfinite(im.z_m);
  if (targets.empty() && planes.empty())
    throw DegenerateError(m.path + ": degenerate data: neither targets nor plane images to refine from");
  out.targets = targets.size();
  out.planes = planes.size();

  RefineOptions ro;
  ro.pixel_sigma_px = m.pixel_sigma_px;
  ro.survey_sigma_m = m.survey_sigma_m;
  ro.range_sigma_m = m.range_sigma_m;
  ro.plane_distance_sigma_m = m.plane_distance_sigma_m;
  ro.samples_per_plane = m.samples_per_plane;
  ro.candidates.clear();
  for (RefineParam p : allRefineParams())
    if (std::find(m.hold.begin(), m.hold.end(), p) == m.hold.end()) ro.candidates.push_back(p);
  RefineResult& r = out.refine;
  r = degenerateIn(m.path, [&] { return refineCalibration(targets, planes, start, ro); });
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
  out.report_json = refineReportJson(r);
  return out;
}

FovStepResult runFovStep(const std::string& targets_csv, const ScannerParams& start, const FovOptions& options) {
  const TargetsCsv t = loadTargetsFor(targets_csv, start);
  FovStepResult out;
  out.targets = t.targets.size();
  out.fov = degenerateIn(targets_csv, [&] { return calibrateFov(t.targets, start, options); });
  return out;
}

}  // namespace rangenav
