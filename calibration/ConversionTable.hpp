#pragma once
/// \file ConversionTable.hpp
/// Whole-image conversion through per-pixel lookup tables, built once per model.
/// Every model maps a raw range r to a point on a fixed ray, p = p_n + ((r + r0)*delta - s)*d,
/// which is affine in r: p = A + r*B with A = p_n + (r0*delta - s)*d and B = delta*d.
/// Converting an image then costs three multiply-adds per pixel.
#include <vector>

#include "calibration/ScannerModel.hpp"
#include "core/Cloud.hpp"
#include "core/RangeImage.hpp"

namespace rangenav {

class ConversionTable {
public:
  explicit ConversionTable(const ScannerModel& model);

  int rows() const { return rows_; }
  int cols() const { return cols_; }

  /// Converts `image` (which must be rows() x cols()) into `cloud` (resized as needed).
  /// Invalid pixels become NaN points; intensity is copied (NaN when the image has none).
  void convert(const RangeImage& image, OrganizedCloud& cloud) const;
  OrganizedCloud convert(const RangeImage& image) const;

private:
  struct Entry {
    float ax, ay, az;  ///< A [m]
    float bx, by, bz;  ///< B [m per range unit]
  };
  int rows_, cols_;
  std::vector<Entry> lut_;
};

/// Reference conversion that evaluates the model per pixel (trigonometry every time).
/// Kept for tests and for the benchmark's baseline.
void convertDirect(const ScannerModel& model, const RangeImage& image, OrganizedCloud& cloud);

}  // namespace rangenav
