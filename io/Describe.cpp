/// \file Describe.cpp
/// JSON summary of a range image or cloud file (`rangenav info FILE`).
#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Json.hpp"
#include "io/CloudIO.hpp"
#include "io/Detail.hpp"
#include "io/RangeIO.hpp"

namespace rangenav {
namespace {

using Json = nlohmann::ordered_json;

void describeImage(Json& j, const RangeImage& image) {
  j["kind"] = "range image";
  j["rows"] = image.rows;
  j["cols"] = image.cols;
  j["valid_pixels"] = image.validCount();
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (std::size_t i = 0; i < image.size(); ++i) {
    if (!image.valid[i]) continue;
    lo = std::min(lo, image.range[i]);
    hi = std::max(hi, image.range[i]);
  }
  const bool any = image.validCount() > 0;
  j["range_min"] = any ? Json(lo) : Json(nullptr);
  j["range_max"] = any ? Json(hi) : Json(nullptr);
  j["range_type"] = toString(image.range_type);
  j["has_intensity"] = image.hasIntensity();
}

void describeCloud(Json& j, const OrganizedCloud& cloud) {
  j["kind"] = "cloud";
  j["rows"] = cloud.rows;
  j["cols"] = cloud.cols;
  std::size_t finite = 0;
  float lo[3] = {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
                 std::numeric_limits<float>::infinity()};
  float hi[3] = {-lo[0], -lo[1], -lo[2]};
  for (const auto& p : cloud.points) {
    const float v[3] = {p.x, p.y, p.z};
    if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) continue;
    ++finite;
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], v[k]);
      hi[k] = std::max(hi[k], v[k]);
    }
  }
  j["valid_pixels"] = finite;
  if (finite == 0) {
    j["bounding_box"] = nullptr;
  } else {
    j["bounding_box"] = {{"min", {lo[0], lo[1], lo[2]}}, {"max", {hi[0], hi[1], hi[2]}}};
  }
}

}  // namespace

std::string describeFile(const std::string& path, const RangeReadOptions& options, const std::string& name) {
  const FileProbe probe = probeFile(path);  // header only: which reader to use
  Json j;
  j["file"] = name.empty() ? path : name;
  j["kind"] = nullptr;  // keeps the key order file, kind, format, ...
  j["format"] = probe.format;
  if (probe.kind == FileProbe::Kind::RangeImage) {
    RangeImage image;
    if (probe.format == "usf") image = readUsf(path, options);
    else if (probe.format == "pgm") image = readPgm(path, options);
    else image = readRangePcd(path, options);
    describeImage(j, image);
    if (probe.format == "pgm" && image.hasIntensity()) j["intensity_file"] = intensityPgmBeside(name.empty() ? path : name);
  } else {
    const CloudFileData data = readCloudFile(path);
    describeCloud(j, data.cloud);
    j["fields"] = data.fields;
  }
  if (probe.format == "pcd" || probe.format == "ply") j["encoding"] = probe.encoding;
  return dumpJson(j);
}

}  // namespace rangenav
