#pragma once
/// \file ConversionTable.hpp
/// Whole-image conversion through per-pixel lookup tables, built once per model.
/// Every model maps a raw range r to a point on a fixed ray, p = p_n + ((r + r0)*delta - s)*d.
/// Nearly all of it is separable into per-column and per-row factors (the mirror angles alpha and
/// beta depend on the column and the row alone):
///   d   = col_dir (*) row_dir                      (component-wise; all three models)
///   p_n = (h2*tan(a) + dz(a)*tan(a)*t(b), dz(a)*t(b), dz(a)),  t(b) = tan(theta + b/2)
/// Only the internal path s mixes the two, so one float per pixel, k = r0*delta - s, is stored.
/// Converting then costs about ten multiply-adds per pixel (eight pixels at a time with AVX2+FMA,
/// chosen at run time, four with SSE2) and
/// reads little more memory than a copy of the output.
#include <vector>

#include "camera/ScannerModel.hpp"
#include "core/Cloud.hpp"
#include "core/RangeImage.hpp"

namespace rangenav {

/// Which inner loop converts a row. `Auto` picks the widest one the CPU supports (AVX2+FMA, then
/// SSE2, then scalar); the others are for tests and benchmarks. All agree to float rounding.
enum class ConvertKernel { Auto, Scalar, Sse2, Avx2 };
const char* toString(ConvertKernel k);
/// True if `k` was compiled in and the CPU running this process can execute it.
bool convertKernelSupported(ConvertKernel k);

class ConversionTable {
public:
  explicit ConversionTable(const ScannerModel& model);

  int rows() const { return rows_; }
  int cols() const { return cols_; }

  /// Converts `image` (which must be rows() x cols()) into `cloud` (resized as needed).
  /// Invalid pixels become NaN points; intensity is copied (NaN when the image has none).
  /// Throws InputError if a kernel other than Auto is asked for and not supported.
  void convert(const RangeImage& image, OrganizedCloud& cloud, ConvertKernel kernel = ConvertKernel::Auto) const;
  OrganizedCloud convert(const RangeImage& image, ConvertKernel kernel = ConvertKernel::Auto) const;

private:
  struct RowFactors {
    float dx, dy, dz;  ///< direction factors [1]
    float t;           ///< tan(theta + beta/2) for the mirror model, 0 otherwise [1]
  };
  int rows_, cols_;
  float delta_;                      ///< [m per range unit]
  std::vector<float> k_;             ///< per pixel r0*delta - s [m]
  std::vector<float> col_dx_, col_dy_, col_dz_, col_pz_, col_px_, col_pxt_;  ///< per column (SoA)
  std::vector<RowFactors> row_;      ///< per row
};

/// Reference conversion that evaluates the model per pixel (trigonometry every time).
/// Kept for tests and for the benchmark's baseline.
void convertDirect(const ScannerModel& model, const RangeImage& image, OrganizedCloud& cloud);

}  // namespace rangenav
