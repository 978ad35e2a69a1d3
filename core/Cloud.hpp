#pragma once
/// \file Cloud.hpp
/// A calibrated, organized point cloud in the scanner frame, free of PCL so the model and
/// simulator stay light. Invalid pixels hold NaN coordinates. Layout matches the first four
/// floats of pcl::PointXYZI's data so that conversion is a plain copy per point.
#include <cmath>
#include <cstddef>
#include <vector>

namespace rangenav {

struct CloudPoint {
  float x, y, z;      ///< [m], scanner frame (x along the nodding-mirror axis, y up, z out)
  float intensity;    ///< sensor intensity, NaN when the image had none
};

static_assert(sizeof(CloudPoint) == 4 * sizeof(float), "CloudPoint must be four packed floats");

/// True when x, y and z are all finite (invalid pixels are NaN points).
inline bool isFinite(const CloudPoint& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

struct OrganizedCloud {
  int rows = 0;
  int cols = 0;
  std::vector<CloudPoint> points;  ///< rows*cols, row-major; NaN x/y/z where invalid

  std::size_t size() const { return points.size(); }
  std::size_t validCount() const;
};

}  // namespace rangenav
