#include "camera/ConversionTable.hpp"

#include <cmath>
#include <chrono>
#include <cstring>
#include <future>
#include <limits>
#include <list>
#include <mutex>
#if defined(__SSE2__)
#include <emmintrin.h>
#include <xmmintrin.h>
#endif
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define RANGENAV_CONVERT_AVX2 1
#else
#define RANGENAV_CONVERT_AVX2 0
#endif

#include "camera/Equations.hpp"
#include "core/Error.hpp"

namespace rangenav {

ConversionTable::ConversionTable(const ScannerModel& model)
    : params_(model.params()),
      rows_(model.params().rows),
      cols_(model.params().cols),
      delta_(static_cast<float>(model.params().range_unit_m)),
      k_(static_cast<std::size_t>(rows_) * cols_),
      row_(rows_),
      exit_points_(static_cast<std::size_t>(rows_) * cols_, Eigen::Vector3d::Zero()) {
  const ScannerParams& p = model.params();
  const bool mirror = p.model == ModelKind::Mirror;
  const bool ae = p.model == ModelKind::AzimuthElevation;
  for (std::vector<float>* v : {&col_dx_, &col_dy_, &col_dz_, &col_pz_, &col_px_, &col_pxt_}) v->resize(cols_);
  // Eq. (3)'s factors in double: dz and tan(alpha) per column, tan(theta + beta/2) per row.
  std::vector<double> dz(static_cast<std::size_t>(cols_), 0.0), tan_a(static_cast<std::size_t>(cols_), 0.0);
  std::vector<double> nod(static_cast<std::size_t>(rows_), 0.0);
  // Directions (eq. 6 and the spherical models) split into a column and a row factor:
  // mirror and orthogonal (sin a, cos a, cos a) (*) (1, sin b, cos b),
  // azimuth-elevation (sin a, 1, cos a) (*) (cos b, sin b, cos b).
  for (int col = 0; col < cols_; ++col) {
    const double a = model.alpha(col);
    const double sa = std::sin(a), ca = std::cos(a);
    if (mirror) {
      dz[col] = eq::exitDepth(p.h1_m, p.facet_slope_rad, a);
      tan_a[col] = std::tan(a);
    }
    // Eq. (3) is affine in the row's nod factor t: p_n(t) = p_n(0) + t * (p_n with h2 = 0 at t = 1).
    const Eigen::Vector3d at0 = eq::exitPoint(p.h2_m, dz[col], 0.0, tan_a[col]);
    const Eigen::Vector3d slope = eq::exitPoint(0.0, dz[col], 1.0, tan_a[col]);
    col_dx_[col] = float(sa);
    col_dy_[col] = float(ae ? 1.0 : ca);
    col_dz_[col] = float(ca);
    col_pz_[col] = float(at0.z());     // dz: z0 = dz, y0 = dz * t
    col_px_[col] = float(at0.x());     // h2 tan a
    col_pxt_[col] = float(slope.x());  // dz tan a
  }
  for (int row = 0; row < rows_; ++row) {
    const double b = model.beta(row);
    const double sb = std::sin(b), cb = std::cos(b);
    if (mirror) nod[row] = eq::nodFactor(p.nod_angle_rad, b);
    row_[row] = ae ? RowFactors{float(cb), float(sb), float(cb), 0.0f} : RowFactors{1.0f, float(sb), float(cb), float(nod[row])};
  }
  // k = r0*delta - s per pixel, s the internal path of eq. (4) (zero for the spherical models).
  const double r0_delta = p.standoffDistance();
  // The exit points p_n are those of ScannerModel::ray (eq. 3 with the same arguments, in double).
  for (int row = 0; row < rows_; ++row)
    for (int col = 0; col < cols_; ++col) {
      const std::size_t i = static_cast<std::size_t>(row) * cols_ + col;
      double s = 0.0;
      if (mirror) {
        exit_points_[i] = eq::exitPoint(p.h2_m, dz[col], nod[row], tan_a[col]);
        s = eq::internalPath(p.l_m, p.h2_m, exit_points_[i]);
      }
      k_[i] = float(r0_delta - s);
    }
}

bool sameGeometry(const ScannerParams& a, const ScannerParams& b) {
  return a.model == b.model && a.rows == b.rows && a.cols == b.cols && a.h_fov_rad == b.h_fov_rad &&
         a.v_fov_rad == b.v_fov_rad && a.h_offset_rad == b.h_offset_rad && a.v_offset_rad == b.v_offset_rad &&
         a.standoff_units == b.standoff_units && a.range_unit_m == b.range_unit_m && a.h1_m == b.h1_m &&
         a.h2_m == b.h2_m && a.l_m == b.l_m && a.facet_slope_rad == b.facet_slope_rad &&
         a.nod_angle_rad == b.nod_angle_rad && a.angle_step == b.angle_step && a.range_bits == b.range_bits;
}

namespace {
/// One cache entry: the table is built outside the lock (a 512 x 512 table takes about a
/// millisecond); callers asking for the same model meanwhile wait on the shared future.
struct TableEntry {
  ScannerParams params;
  std::shared_future<std::shared_ptr<const ConversionTable>> table;
};
bool isReady(const std::shared_future<std::shared_ptr<const ConversionTable>>& f) {
  return f.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
}
struct TableCache {
  std::mutex mutex;
  std::list<TableEntry> entries;  ///< most recently used first
  TableCacheStats stats;
};
TableCache& tableCache() {
  static TableCache cache;
  return cache;
}
}  // namespace

std::shared_ptr<const ConversionTable> sharedConversionTable(const ScannerParams& params) {
  TableCache& c = tableCache();
  std::promise<std::shared_ptr<const ConversionTable>> promise;
  std::shared_future<std::shared_ptr<const ConversionTable>> future;
  bool build = false;
  {
    std::lock_guard<std::mutex> lock(c.mutex);
    for (auto it = c.entries.begin(); it != c.entries.end(); ++it)
      if (sameGeometry(it->params, params)) {
        c.entries.splice(c.entries.begin(), c.entries, it);
        future = c.entries.front().table;
        ++c.stats.hits;
        break;
      }
    if (!future.valid()) {
      future = promise.get_future().share();
      c.entries.push_front(TableEntry{params, future});
      if (c.entries.size() > kTableCacheSize) c.entries.pop_back();
      ++c.stats.builds;
      build = true;
    }
  }
  if (build) {
    try {
      promise.set_value(std::make_shared<const ConversionTable>(ScannerModel(params)));
    } catch (...) {
      // A model that does not build is not kept: remove the entry, hand the error to any waiter.
      {
        std::lock_guard<std::mutex> lock(c.mutex);
        c.entries.remove_if([&](const TableEntry& e) { return sameGeometry(e.params, params) && !isReady(e.table); });
      }
      promise.set_exception(std::current_exception());
    }
  }
  return future.get();
}

TableCacheStats tableCacheStats() {
  TableCache& c = tableCache();
  std::lock_guard<std::mutex> lock(c.mutex);
  return c.stats;
}

namespace {
void checkSize(const RangeImage& image, const ScannerParams& p) {
  checkImageSize(image.rows, image.cols, p, "range image");
  image.checkConsistent("range image");
}
}  // namespace

namespace {
/// Everything one row's kernel needs: the image row, the per-pixel k, the column tables and the
/// row factors. Kernels convert columns [begin, cols) and return where they stopped.
struct RowJob {
  const double* range;
  const std::uint8_t* valid;
  const double* inten;  ///< nullptr when the image has no intensity
  const float* k;
  const float *cdx, *cdy, *cdz, *cpz, *cpx, *cpxt;
  float rdx, rdy, rdz, t, delta;
  int cols;
  float* out;  ///< four floats per pixel (x, y, z, intensity)
};

int rowScalar(const RowJob& j, int col) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (; col < j.cols; ++col) {
    const float r = j.valid[col] ? static_cast<float>(j.range[col]) : nan;
    const float pz = j.cpz[col], py = pz * j.t, px = j.cpx[col] + j.cpxt[col] * j.t;
    const float L = j.k[col] + r * j.delta;
    j.out[4 * col + 0] = px + L * (j.cdx[col] * j.rdx);
    j.out[4 * col + 1] = py + L * (j.cdy[col] * j.rdy);
    j.out[4 * col + 2] = pz + L * (j.cdz[col] * j.rdz);
    j.out[4 * col + 3] = j.inten ? static_cast<float>(j.inten[col]) : nan;
  }
  return col;
}

#if defined(__SSE2__)
int rowSse2(const RowJob& j, int col) {
  const __m128 vnan = _mm_set1_ps(std::numeric_limits<float>::quiet_NaN());
  const __m128 vdelta = _mm_set1_ps(j.delta), vt = _mm_set1_ps(j.t);
  const __m128 rdx = _mm_set1_ps(j.rdx), rdy = _mm_set1_ps(j.rdy), rdz = _mm_set1_ps(j.rdz);
  for (; col + 4 <= j.cols; col += 4) {
    __m128 r = _mm_movelh_ps(_mm_cvtpd_ps(_mm_loadu_pd(j.range + col)), _mm_cvtpd_ps(_mm_loadu_pd(j.range + col + 2)));
    std::int32_t vbits;
    std::memcpy(&vbits, j.valid + col, 4);
    __m128i vi = _mm_unpacklo_epi8(_mm_cvtsi32_si128(vbits), _mm_setzero_si128());
    vi = _mm_unpacklo_epi16(vi, _mm_setzero_si128());
    const __m128 invalid = _mm_castsi128_ps(_mm_cmpeq_epi32(vi, _mm_setzero_si128()));
    r = _mm_or_ps(_mm_andnot_ps(invalid, r), _mm_and_ps(invalid, vnan));
    __m128 it = j.inten ? _mm_movelh_ps(_mm_cvtpd_ps(_mm_loadu_pd(j.inten + col)),
                                        _mm_cvtpd_ps(_mm_loadu_pd(j.inten + col + 2)))
                        : vnan;
    const __m128 pz = _mm_loadu_ps(j.cpz + col);
    const __m128 py = _mm_mul_ps(pz, vt);
    const __m128 px = _mm_add_ps(_mm_loadu_ps(j.cpx + col), _mm_mul_ps(_mm_loadu_ps(j.cpxt + col), vt));
    const __m128 L = _mm_add_ps(_mm_loadu_ps(j.k + col), _mm_mul_ps(r, vdelta));
    __m128 x = _mm_add_ps(px, _mm_mul_ps(L, _mm_mul_ps(_mm_loadu_ps(j.cdx + col), rdx)));
    __m128 y = _mm_add_ps(py, _mm_mul_ps(L, _mm_mul_ps(_mm_loadu_ps(j.cdy + col), rdy)));
    __m128 z = _mm_add_ps(pz, _mm_mul_ps(L, _mm_mul_ps(_mm_loadu_ps(j.cdz + col), rdz)));
    _MM_TRANSPOSE4_PS(x, y, z, it);
    float* o = j.out + 4 * col;
    _mm_storeu_ps(o, x);
    _mm_storeu_ps(o + 4, y);
    _mm_storeu_ps(o + 8, z);
    _mm_storeu_ps(o + 12, it);
  }
  return col;
}
#endif

#if RANGENAV_CONVERT_AVX2
/// Eight pixels at a time with AVX2 and FMA. Compiled for those instructions only in this
/// function and called only when the CPU reports them (no -march flag for the whole build).
__attribute__((target("avx2,fma"))) int rowAvx2(const RowJob& j, int col) {
  const __m256 vnan = _mm256_set1_ps(std::numeric_limits<float>::quiet_NaN());
  const __m256 vdelta = _mm256_set1_ps(j.delta), vt = _mm256_set1_ps(j.t);
  const __m256 rdx = _mm256_set1_ps(j.rdx), rdy = _mm256_set1_ps(j.rdy), rdz = _mm256_set1_ps(j.rdz);
  for (; col + 8 <= j.cols; col += 8) {
    __m256 r = _mm256_set_m128(_mm256_cvtpd_ps(_mm256_loadu_pd(j.range + col + 4)),
                               _mm256_cvtpd_ps(_mm256_loadu_pd(j.range + col)));
    std::int64_t vbits;
    std::memcpy(&vbits, j.valid + col, 8);
    const __m256i vi = _mm256_cvtepu8_epi32(_mm_cvtsi64_si128(vbits));
    const __m256 invalid = _mm256_castsi256_ps(_mm256_cmpeq_epi32(vi, _mm256_setzero_si256()));
    r = _mm256_blendv_ps(r, vnan, invalid);
    const __m256 it = j.inten ? _mm256_set_m128(_mm256_cvtpd_ps(_mm256_loadu_pd(j.inten + col + 4)),
                                                _mm256_cvtpd_ps(_mm256_loadu_pd(j.inten + col)))
                              : vnan;
    const __m256 pz = _mm256_loadu_ps(j.cpz + col);
    const __m256 py = _mm256_mul_ps(pz, vt);
    const __m256 px = _mm256_fmadd_ps(_mm256_loadu_ps(j.cpxt + col), vt, _mm256_loadu_ps(j.cpx + col));
    const __m256 L = _mm256_fmadd_ps(r, vdelta, _mm256_loadu_ps(j.k + col));
    const __m256 x = _mm256_fmadd_ps(L, _mm256_mul_ps(_mm256_loadu_ps(j.cdx + col), rdx), px);
    const __m256 y = _mm256_fmadd_ps(L, _mm256_mul_ps(_mm256_loadu_ps(j.cdy + col), rdy), py);
    const __m256 z = _mm256_fmadd_ps(L, _mm256_mul_ps(_mm256_loadu_ps(j.cdz + col), rdz), pz);
    // 4 x 8 -> 8 x 4 transpose, within 128-bit lanes first, then across them.
    const __m256 xy_lo = _mm256_unpacklo_ps(x, y), xy_hi = _mm256_unpackhi_ps(x, y);
    const __m256 zi_lo = _mm256_unpacklo_ps(z, it), zi_hi = _mm256_unpackhi_ps(z, it);
    const __m256 p04 = _mm256_shuffle_ps(xy_lo, zi_lo, 0x44), p15 = _mm256_shuffle_ps(xy_lo, zi_lo, 0xEE);
    const __m256 p26 = _mm256_shuffle_ps(xy_hi, zi_hi, 0x44), p37 = _mm256_shuffle_ps(xy_hi, zi_hi, 0xEE);
    float* o = j.out + 4 * col;
    _mm256_storeu_ps(o, _mm256_permute2f128_ps(p04, p15, 0x20));
    _mm256_storeu_ps(o + 8, _mm256_permute2f128_ps(p26, p37, 0x20));
    _mm256_storeu_ps(o + 16, _mm256_permute2f128_ps(p04, p15, 0x31));
    _mm256_storeu_ps(o + 24, _mm256_permute2f128_ps(p26, p37, 0x31));
  }
  return col;
}
#endif

ConvertKernel resolve(ConvertKernel k) {
  if (k != ConvertKernel::Auto) {
    if (!convertKernelSupported(k))
      throw InputError(std::string("conversion kernel '") + toString(k) + "' is not supported on this CPU or build");
    return k;
  }
  if (convertKernelSupported(ConvertKernel::Avx2)) return ConvertKernel::Avx2;
  if (convertKernelSupported(ConvertKernel::Sse2)) return ConvertKernel::Sse2;
  return ConvertKernel::Scalar;
}
}  // namespace

const char* toString(ConvertKernel k) {
  switch (k) {
    case ConvertKernel::Auto: return "auto";
    case ConvertKernel::Scalar: return "scalar";
    case ConvertKernel::Sse2: return "sse2";
    case ConvertKernel::Avx2: return "avx2";
  }
  return "?";
}

bool convertKernelSupported(ConvertKernel k) {
  switch (k) {
    case ConvertKernel::Auto:
    case ConvertKernel::Scalar: return true;
    case ConvertKernel::Sse2:
#if defined(__SSE2__)
      return true;
#else
      return false;
#endif
    case ConvertKernel::Avx2:
#if RANGENAV_CONVERT_AVX2
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
      return false;
#endif
  }
  return false;
}

void ConversionTable::convert(const RangeImage& image, OrganizedCloud& cloud, ConvertKernel kernel) const {
  checkSize(image, params_);
  const ConvertKernel use = resolve(kernel);
  cloud.rows = rows_;
  cloud.cols = cols_;
  cloud.points.resize(image.size());
  const bool has_intensity = image.hasIntensity();
  RowJob j{};
  j.cdx = col_dx_.data();
  j.cdy = col_dy_.data();
  j.cdz = col_dz_.data();
  j.cpz = col_pz_.data();
  j.cpx = col_px_.data();
  j.cpxt = col_pxt_.data();
  j.delta = delta_;
  j.cols = cols_;
  for (int row = 0; row < rows_; ++row) {
    const std::size_t base = static_cast<std::size_t>(row) * cols_;
    j.range = image.range.data() + base;
    j.valid = image.valid.data() + base;
    j.inten = has_intensity ? image.intensity.data() + base : nullptr;
    j.k = k_.data() + base;
    j.out = &cloud.points[base].x;  // CloudPoint is four packed floats
    j.rdx = row_[row].dx;
    j.rdy = row_[row].dy;
    j.rdz = row_[row].dz;
    j.t = row_[row].t;
    int col = 0;
    switch (use) {
#if RANGENAV_CONVERT_AVX2
      case ConvertKernel::Avx2: col = rowAvx2(j, col); break;
#endif
#if defined(__SSE2__)
      case ConvertKernel::Sse2: col = rowSse2(j, col); break;
#endif
      default: break;
    }
    rowScalar(j, col);  // the remaining columns (all of them for the scalar kernel)
  }
}

OrganizedCloud ConversionTable::convert(const RangeImage& image, ConvertKernel kernel) const {
  OrganizedCloud c;
  convert(image, c, kernel);
  return c;
}

void convertDirect(const ScannerModel& model, const RangeImage& image, OrganizedCloud& cloud) {
  checkSize(image, model.params());
  cloud.rows = image.rows;
  cloud.cols = image.cols;
  cloud.points.resize(image.size());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int row = 0; row < image.rows; ++row) {
    for (int col = 0; col < image.cols; ++col) {
      const std::size_t i = image.index(row, col);
      CloudPoint& q = cloud.points[i];
      q.intensity = image.hasIntensity() ? static_cast<float>(image.intensity[i]) : nan;
      if (!image.valid[i]) {
        q.x = q.y = q.z = nan;
        continue;
      }
      const Eigen::Vector3d p = model.toPoint(row, col, image.range[i]);
      q.x = float(p.x());
      q.y = float(p.y());
      q.z = float(p.z());
    }
  }
}

}  // namespace rangenav
