/// \file RangeFilters.cpp
/// Median (pcl::MedianFilter on an organized grid of (col, row, range) points, NaN = invalid) and
/// range gating.
#include "filters/RangeFilters.hpp"

#include <pcl/filters/median_filter.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <limits>
#include <string>

#include "core/Error.hpp"
#include "io/PclConsole.hpp"

namespace rangenav {

RangeImage medianFilter(const RangeImage& image, int k) {
  if (k < 1 || k % 2 == 0) throw ConfigError("median: window k must be odd and >= 1, got " + std::to_string(k));
  image.checkConsistent("median filter input");
  if (k == 1 || image.size() == 0) return image;
  // pcl::MedianFilter needs height > 1 to call a cloud organized.
  if (image.rows == 1) throw InputError("median: the image has a single row; a k x k median needs rows > 1");
  silencePclConsole();
  pcl::PointCloud<pcl::PointXYZ>::Ptr grid(new pcl::PointCloud<pcl::PointXYZ>(static_cast<std::uint32_t>(image.cols),
                                                                                 static_cast<std::uint32_t>(image.rows)));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int r = 0; r < image.rows; ++r)
    for (int c = 0; c < image.cols; ++c) {
      const std::size_t i = image.index(r, c);
      const bool ok = image.valid[i] && std::isfinite(image.range[i]);
      (*grid)(static_cast<std::size_t>(c), static_cast<std::size_t>(r)) =
          pcl::PointXYZ(static_cast<float>(c), static_cast<float>(r), ok ? static_cast<float>(image.range[i]) : nan);
    }
  grid->is_dense = false;
  pcl::MedianFilter<pcl::PointXYZ> median;
  median.setInputCloud(grid);
  median.setWindowSize(k);
  pcl::PointCloud<pcl::PointXYZ> out;
  median.filter(out);
  if (out.size() != image.size()) throw Error("median: pcl::MedianFilter returned " + std::to_string(out.size()) + " points");
  RangeImage result = image;
  for (int r = 0; r < image.rows; ++r)
    for (int c = 0; c < image.cols; ++c) {
      const std::size_t i = image.index(r, c);
      if (image.valid[i] && std::isfinite(image.range[i]))
        result.range[i] = static_cast<double>(out(static_cast<std::size_t>(c), static_cast<std::size_t>(r)).z);
    }
  return result;
}

RangeGateResult rangeGate(const RangeImage& image, const RangeGateOptions& o) {
  if (std::isnan(o.min_units) || std::isnan(o.max_units) || o.min_units > o.max_units)
    throw ConfigError("range gate: need min_units <= max_units");
  if (o.wrap_window != 0 && (o.wrap_window < 3 || o.wrap_window % 2 == 0))
    throw ConfigError("range gate: wrap_window must be 0 (off) or odd >= 3, got " + std::to_string(o.wrap_window));
  if (!(o.wrap_jump_units > 0)) throw ConfigError("range gate: wrap_jump_units must be > 0");
  image.checkConsistent("range gate input");
  RangeGateResult g;
  g.image = image;
  g.mask.assign(image.size(), GateReason::Kept);
  for (std::size_t i = 0; i < image.size(); ++i) {
    if (!image.valid[i]) {
      g.mask[i] = GateReason::Invalid;
    } else if (image.range[i] < o.min_units) {
      g.mask[i] = GateReason::BelowMin;
      g.image.valid[i] = 0;
      ++g.below_min;
    } else if (image.range[i] > o.max_units) {
      g.mask[i] = GateReason::AboveMax;
      g.image.valid[i] = 0;
      ++g.above_max;
    }
  }
  if (o.wrap_window != 0 && image.rows > 1) {
    const RangeImage med = medianFilter(g.image, o.wrap_window);
    RangeImage& out = g.image;
    for (std::size_t i = 0; i < image.size(); ++i)
      if (out.valid[i] && std::fabs(out.range[i] - med.range[i]) > o.wrap_jump_units) {
        g.mask[i] = GateReason::WrapSuspect;
        ++g.wrap_suspects;
      }
    for (std::size_t i = 0; i < image.size(); ++i)
      if (g.mask[i] == GateReason::WrapSuspect) out.valid[i] = 0;
  }
  return g;
}

}  // namespace rangenav
