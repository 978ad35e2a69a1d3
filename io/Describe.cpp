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

/// Running min, max and mean of one field's finite values, and the count of the others.
class FieldStats {
public:
  void add(double v) {
    if (!std::isfinite(v)) {
      ++invalid_;
      return;
    }
    ++count_;
    min_ = std::min(min_, v);
    max_ = std::max(max_, v);
    sum_ += v;
  }
  void addInvalid() { ++invalid_; }
  Json json() const {
    const bool any = count_ > 0;
    return {{"count", count_},
            {"invalid", invalid_},
            {"min", any ? Json(min_) : Json(nullptr)},
            {"max", any ? Json(max_) : Json(nullptr)},
            {"mean", any ? Json(sum_ / static_cast<double>(count_)) : Json(nullptr)}};
  }

private:
  std::size_t count_ = 0, invalid_ = 0;
  double min_ = std::numeric_limits<double>::infinity(), max_ = -std::numeric_limits<double>::infinity();
  double sum_ = 0.0;  ///< long sums of ~1e6 values: double keeps ~1e-10 relative error, plenty here
};

/// Range images: `range` over the pixels with a return (the others counted invalid) and
/// `intensity` when the image has it (non-finite values counted invalid).
Json imageStats(const RangeImage& image) {
  FieldStats range, intensity;
  for (std::size_t i = 0; i < image.size(); ++i) {
    if (image.valid[i]) range.add(image.range[i]);
    else range.addInvalid();
    if (image.hasIntensity()) intensity.add(image.intensity[i]);
  }
  Json j;
  j["range"] = range.json();
  if (image.hasIntensity()) j["intensity"] = intensity.json();
  return j;
}

/// Clouds: x, y, z and (when the file has it) intensity; NaN and infinite values counted invalid.
Json cloudStats(const CloudFileData& data) {
  FieldStats x, y, z, intensity;
  for (const CloudPoint& p : data.cloud.points) {
    x.add(p.x);
    y.add(p.y);
    z.add(p.z);
    intensity.add(p.intensity);
  }
  Json j;
  j["x"] = x.json();
  j["y"] = y.json();
  j["z"] = z.json();
  if (data.has_intensity) j["intensity"] = intensity.json();
  return j;
}

}  // namespace

std::string describeFile(const std::string& path, const RangeReadOptions& options, const std::string& name, bool stats) {
  const FileProbe probe = probeFile(path);  // header only: which reader to use
  Json j, field_stats;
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
    if (stats) field_stats = imageStats(image);
  } else {
    const CloudFileData data = readCloudFile(path);
    describeCloud(j, data.cloud);
    j["fields"] = data.fields;
    if (stats) field_stats = cloudStats(data);
  }
  if (probe.format == "pcd" || probe.format == "ply") j["encoding"] = probe.encoding;
  if (stats) j["stats"] = std::move(field_stats);  // last, after the description
  return dumpJson(j);
}

}  // namespace rangenav
