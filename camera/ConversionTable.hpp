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
#include <memory>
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
  /// The model the table was built from.
  const ScannerParams& params() const { return params_; }
  /// Every pixel's beam origin, row-major (rows() x cols()): the exit point p_n of eq. (3) for the
  /// mirror model, the sensor origin (zero) for the spherical models [m]. The same values as
  /// ScannerModel::ray(row, col).origin, computed once with the table so that occupancy and
  /// navigation read them instead of evaluating the model per pixel.
  const std::vector<Eigen::Vector3d>& exitPoints() const { return exit_points_; }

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
  ScannerParams params_;
  int rows_, cols_;
  float delta_;                      ///< [m per range unit]
  std::vector<float> k_;             ///< per pixel r0*delta - s [m]
  std::vector<float> col_dx_, col_dy_, col_dz_, col_pz_, col_px_, col_pxt_;  ///< per column (SoA)
  std::vector<RowFactors> row_;      ///< per row
  std::vector<Eigen::Vector3d> exit_points_;  ///< per pixel p_n [m]
};

/// The conversion table of `params`, built once per distinct model per process and then shared
/// read-only: batch workers, pipeline instances and the navigation loop that use the same model
/// get the same table. Thread-safe; a second caller asking for a table being built waits for it.
/// Models are the same when every geometric field is equal (the `profile` label is ignored).
/// The cache keeps the most recently used kTableCacheSize tables.
std::shared_ptr<const ConversionTable> sharedConversionTable(const ScannerParams& params);
inline constexpr std::size_t kTableCacheSize = 8;

/// How often sharedConversionTable built a table and how often it returned one already built
/// (since the start of the process); for tests and benchmarks.
struct TableCacheStats {
  std::size_t builds = 0, hits = 0;
};
TableCacheStats tableCacheStats();

/// True if the two models give the same geometry (every field but `profile`).
bool sameGeometry(const ScannerParams& a, const ScannerParams& b);

/// Reference conversion that evaluates the model per pixel (trigonometry every time).
/// Kept for tests and for the benchmark's baseline.
void convertDirect(const ScannerModel& model, const RangeImage& image, OrganizedCloud& cloud);

}  // namespace rangenav
