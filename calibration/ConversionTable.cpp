#include "calibration/ConversionTable.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#if defined(__SSE2__)
#include <emmintrin.h>
#include <xmmintrin.h>
#endif

#include "core/Error.hpp"

namespace rangenav {

ConversionTable::ConversionTable(const ScannerModel& model)
    : rows_(model.params().rows),
      cols_(model.params().cols),
      delta_(static_cast<float>(model.params().range_unit_m)),
      k_(static_cast<std::size_t>(rows_) * cols_),
      row_(rows_) {
  const ScannerParams& p = model.params();
  const bool mirror = p.model == ModelKind::Mirror;
  const bool ae = p.model == ModelKind::AzimuthElevation;
  for (std::vector<float>* v : {&col_dx_, &col_dy_, &col_dz_, &col_pz_, &col_px_, &col_pxt_}) v->resize(cols_);
  for (int col = 0; col < cols_; ++col) {
    const double a = model.alpha(col);
    const double sa = std::sin(a), ca = std::cos(a), ta = std::tan(a);
    const double dz = mirror ? -p.h1_m * (1.0 - ca) / std::tan(p.facet_slope) : 0.0;
    col_dx_[col] = float(sa);
    col_dy_[col] = float(ae ? 1.0 : ca);
    col_dz_[col] = float(ca);
    col_pz_[col] = float(dz);
    col_px_[col] = float(mirror ? p.h2_m * ta : 0.0);
    col_pxt_[col] = float(dz * ta);
  }
  for (int row = 0; row < rows_; ++row) {
    const double b = model.beta(row);
    const double sb = std::sin(b), cb = std::cos(b);
    row_[row] = ae ? RowFactors{float(cb), float(sb), float(cb), 0.0f}
                   : RowFactors{1.0f, float(sb), float(cb), float(mirror ? std::tan(p.nod_angle + b / 2.0) : 0.0)};
  }
  const double r0_delta = p.standoffDistance();
  for (int row = 0; row < rows_; ++row)
    for (int col = 0; col < cols_; ++col)
      k_[static_cast<std::size_t>(row) * cols_ + col] = float(r0_delta - model.ray(row, col).internal_path_m);
}

namespace {
void checkSize(const RangeImage& image, int rows, int cols) {
  if (image.rows != rows || image.cols != cols)
    throw InputError("range image is " + std::to_string(image.rows) + "x" + std::to_string(image.cols) +
                     " but the scanner model expects " + std::to_string(rows) + "x" + std::to_string(cols) +
                     " (rows x cols)");
  image.checkConsistent("range image");
}
}  // namespace

void ConversionTable::convert(const RangeImage& image, OrganizedCloud& cloud) const {
  checkSize(image, rows_, cols_);
  const std::size_t n = image.size();
  cloud.rows = rows_;
  cloud.cols = cols_;
  cloud.points.resize(n);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const bool has_intensity = image.hasIntensity();
  for (int row = 0; row < rows_; ++row) {
    const RowFactors rf = row_[row];
    const std::size_t base = static_cast<std::size_t>(row) * cols_;
    const double* range = image.range.data() + base;
    const std::uint8_t* valid = image.valid.data() + base;
    const double* inten = has_intensity ? image.intensity.data() + base : nullptr;
    const float* k = k_.data() + base;
    float* out = &cloud.points[base].x;  // CloudPoint is four packed floats
    int col = 0;
#if defined(__SSE2__)
    const __m128 vnan = _mm_set1_ps(nan), vdelta = _mm_set1_ps(delta_), vt = _mm_set1_ps(rf.t);
    const __m128 rdx = _mm_set1_ps(rf.dx), rdy = _mm_set1_ps(rf.dy), rdz = _mm_set1_ps(rf.dz);
    for (; col + 4 <= cols_; col += 4) {
      __m128 r = _mm_movelh_ps(_mm_cvtpd_ps(_mm_loadu_pd(range + col)), _mm_cvtpd_ps(_mm_loadu_pd(range + col + 2)));
      std::int32_t vbits;
      std::memcpy(&vbits, valid + col, 4);
      __m128i vi = _mm_unpacklo_epi8(_mm_cvtsi32_si128(vbits), _mm_setzero_si128());
      vi = _mm_unpacklo_epi16(vi, _mm_setzero_si128());
      const __m128 invalid = _mm_castsi128_ps(_mm_cmpeq_epi32(vi, _mm_setzero_si128()));
      r = _mm_or_ps(_mm_andnot_ps(invalid, r), _mm_and_ps(invalid, vnan));
      __m128 it = inten ? _mm_movelh_ps(_mm_cvtpd_ps(_mm_loadu_pd(inten + col)), _mm_cvtpd_ps(_mm_loadu_pd(inten + col + 2)))
                        : vnan;
      const __m128 pz = _mm_loadu_ps(&col_pz_[col]);
      const __m128 py = _mm_mul_ps(pz, vt);
      const __m128 px = _mm_add_ps(_mm_loadu_ps(&col_px_[col]), _mm_mul_ps(_mm_loadu_ps(&col_pxt_[col]), vt));
      const __m128 L = _mm_add_ps(_mm_loadu_ps(k + col), _mm_mul_ps(r, vdelta));
      __m128 x = _mm_add_ps(px, _mm_mul_ps(L, _mm_mul_ps(_mm_loadu_ps(&col_dx_[col]), rdx)));
      __m128 y = _mm_add_ps(py, _mm_mul_ps(L, _mm_mul_ps(_mm_loadu_ps(&col_dy_[col]), rdy)));
      __m128 z = _mm_add_ps(pz, _mm_mul_ps(L, _mm_mul_ps(_mm_loadu_ps(&col_dz_[col]), rdz)));
      _MM_TRANSPOSE4_PS(x, y, z, it);
      _mm_storeu_ps(out + 4 * col, x);
      _mm_storeu_ps(out + 4 * col + 4, y);
      _mm_storeu_ps(out + 4 * col + 8, z);
      _mm_storeu_ps(out + 4 * col + 12, it);
    }
#endif
    for (; col < cols_; ++col) {
      const float r = valid[col] ? static_cast<float>(range[col]) : nan;
      const float pz = col_pz_[col], py = pz * rf.t, px = col_px_[col] + col_pxt_[col] * rf.t;
      const float L = k[col] + r * delta_;
      out[4 * col + 0] = px + L * (col_dx_[col] * rf.dx);
      out[4 * col + 1] = py + L * (col_dy_[col] * rf.dy);
      out[4 * col + 2] = pz + L * (col_dz_[col] * rf.dz);
      out[4 * col + 3] = inten ? static_cast<float>(inten[col]) : nan;
    }
  }
}

OrganizedCloud ConversionTable::convert(const RangeImage& image) const {
  OrganizedCloud c;
  convert(image, c);
  return c;
}

void convertDirect(const ScannerModel& model, const RangeImage& image, OrganizedCloud& cloud) {
  checkSize(image, model.params().rows, model.params().cols);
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
