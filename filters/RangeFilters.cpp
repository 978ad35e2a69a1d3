/// \file RangeFilters.cpp
/// Median (pcl::MedianFilter's result on an organized grid, by an integer SIMD kernel or an
/// nth_element scalar path) and range gating.
#include "filters/RangeFilters.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "core/Error.hpp"

#if defined(__x86_64__)  // SSE2 is part of x86-64; AVX2 is checked at run time
#include <immintrin.h>
#define RANGENAV_FILTER_X86 1
#else
#define RANGENAV_FILTER_X86 0
#endif

namespace rangenav {

const char* toString(FilterKernel k) {
  switch (k) {
    case FilterKernel::Auto: return "auto";
    case FilterKernel::Scalar: return "scalar";
    case FilterKernel::Sse2: return "sse2";
    case FilterKernel::Avx2: return "avx2";
  }
  return "?";
}

bool filterKernelSupported(FilterKernel k) {
  switch (k) {
    case FilterKernel::Auto:
    case FilterKernel::Scalar: return true;
    case FilterKernel::Sse2:
#if RANGENAV_FILTER_X86
      return true;
#else
      return false;
#endif
    case FilterKernel::Avx2:
#if RANGENAV_FILTER_X86
      return __builtin_cpu_supports("avx2");
#else
      return false;
#endif
  }
  return false;
}

FilterKernel resolveFilterKernel(FilterKernel k) {
  if (k != FilterKernel::Auto) {
    if (!filterKernelSupported(k))
      throw InputError(std::string("filter kernel '") + toString(k) + "' is not supported on this CPU or build");
    return k;
  }
  if (filterKernelSupported(FilterKernel::Avx2)) return FilterKernel::Avx2;
  if (filterKernelSupported(FilterKernel::Sse2)) return FilterKernel::Sse2;
  return FilterKernel::Scalar;
}

namespace {

/// A pixel pcl::MedianFilter looks at: valid and finite as a float (its z coordinate).
bool usable(const RangeImage& img, std::size_t i) {
  return img.valid[i] && std::isfinite(static_cast<float>(img.range[i]));
}

/// pcl::MedianFilter, pixel by pixel: the valid values of the clipped window as floats,
/// nth_element at n/2. Pixels that are valid but not finite as floats get their float value.
void medianScalar(const RangeImage& in, int k, RangeImage& out) {
  const int h = k / 2;
  std::vector<float> vals;
  vals.reserve(static_cast<std::size_t>(k) * static_cast<std::size_t>(k));
  for (int r = 0; r < in.rows; ++r)
    for (int c = 0; c < in.cols; ++c) {
      const std::size_t i = in.index(r, c);
      if (!in.valid[i] || !std::isfinite(in.range[i])) continue;
      if (!usable(in, i)) {
        out.range[i] = static_cast<double>(static_cast<float>(in.range[i]));
        continue;
      }
      vals.clear();
      for (int rr = std::max(0, r - h); rr <= std::min(in.rows - 1, r + h); ++rr)
        for (int cc = std::max(0, c - h); cc <= std::min(in.cols - 1, c + h); ++cc) {
          const std::size_t j = in.index(rr, cc);
          if (usable(in, j)) vals.push_back(static_cast<float>(in.range[j]));
        }
      auto mid = vals.begin() + static_cast<std::ptrdiff_t>(vals.size() / 2);
      std::nth_element(vals.begin(), mid, vals.end());
      out.range[i] = static_cast<double>(*mid);
    }
}

#if RANGENAV_FILTER_X86

/// Biased value of a pixel outside the image or invalid: above every candidate of the search.
constexpr std::int16_t kOutside = 0x7FFF;

/// The image as 16-bit values biased by 0x8000 (so that signed 16-bit compares order them as
/// unsigned), with a frame of kOutside: h = k/2 rows above and below, h columns on the left and
/// h + 16 on the right (the last block of a row reads up to 15 columns past the image).
struct BiasedGrid {
  int stride = 0;                      ///< [values] per padded row
  std::vector<std::int16_t> v;         ///< (rows + 2h) x stride
  std::vector<std::uint8_t> centre;    ///< per image pixel: 1 = its median is wanted
};

/// Fills `g` from `in`; false if a usable pixel is not an integer in [0, 65534] (then the scalar
/// path runs).
bool buildGrid(const RangeImage& in, int h, BiasedGrid& g) {
  g.stride = in.cols + 2 * h + 16;
  g.v.assign(static_cast<std::size_t>(in.rows + 2 * h) * static_cast<std::size_t>(g.stride), kOutside);
  g.centre.assign(in.size(), 0);
  for (int r = 0; r < in.rows; ++r) {
    std::int16_t* row = g.v.data() + static_cast<std::size_t>(r + h) * g.stride + h;
    for (int c = 0; c < in.cols; ++c) {
      const std::size_t i = in.index(r, c);
      if (!in.valid[i] || !std::isfinite(in.range[i])) continue;
      const double x = in.range[i];
      if (!(x >= 0 && x <= 65534)) return false;
      const auto u = static_cast<std::uint16_t>(x);
      if (static_cast<double>(u) != x) return false;  // not an integer
      row[c] = static_cast<std::int16_t>(u ^ 0x8000u);
      g.centre[i] = 1;
    }
  }
  return true;
}

/// Number of low bits in which the window values of a block can differ (0..16), and the
/// value those bits start from, from the block's smallest and largest value.
struct SearchRange {
  unsigned prefix = 0;
  int bits = 0;
};
SearchRange searchRange(unsigned lo, unsigned hi) {
  SearchRange s;
  const unsigned diff = lo ^ hi;
  s.bits = diff == 0 ? 0 : 32 - __builtin_clz(diff);
  s.prefix = lo & ~((1u << s.bits) - 1u);
  return s;
}

/// One image row, 16 pixels per step. For each pixel, n = number of valid window values and
/// m = n/2; the median is the largest t with count(values < t) <= m, built bit by bit from
/// the highest bit in which the block's values differ. K = window side (0: given by k).
template <int K>
__attribute__((target("avx2"))) void medianRowAvx2(const BiasedGrid& g, int k, int row, int cols, std::uint16_t* out) {
  const int kk = K ? K : k;
  const int span = kk - 1;  // 2h
  const std::ptrdiff_t stride = g.stride;
  const std::uint8_t* centre = g.centre.data() + static_cast<std::size_t>(row) * cols;
  const __m256i outside = _mm256_set1_epi16(kOutside);
  const __m256i one = _mm256_set1_epi16(1);
  const __m256i bias = _mm256_set1_epi16(static_cast<std::int16_t>(0x8000));
  for (int x0 = 0; x0 < cols; x0 += 16) {
    const int lanes = std::min(16, cols - x0);
    bool any = false;
    for (int l = 0; l < lanes; ++l) any = any || centre[x0 + l];
    if (!any) continue;
    const std::int16_t* base = g.v.data() + static_cast<std::ptrdiff_t>(row) * stride + x0;  // window top-left of lane 0
    // Smallest and largest valid value over the block's windows (a superset of columns is fine).
    __m256i vmin = outside, vmax = _mm256_set1_epi16(std::numeric_limits<std::int16_t>::min()), holes = _mm256_setzero_si256();
    for (int dy = 0; dy < kk; ++dy) {
      const std::int16_t* p = base + dy * stride;
      for (int c = 0;; c = std::min(c + 16, span)) {
        const __m256i x = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + c));
        const __m256i out = _mm256_cmpeq_epi16(x, outside);
        vmin = _mm256_min_epi16(vmin, x);
        vmax = _mm256_max_epi16(vmax, _mm256_xor_si256(x, out));  // outside -> smallest
        holes = _mm256_or_si256(holes, out);
        if (c == span) break;
      }
    }
    const bool full = _mm256_movemask_epi8(holes) == 0;  // every window value valid: n = k*k
    alignas(32) std::int16_t mn[16], mx[16];
    _mm256_store_si256(reinterpret_cast<__m256i*>(mn), vmin);
    _mm256_store_si256(reinterpret_cast<__m256i*>(mx), vmax);
    std::int16_t lo = mn[0], hi = mx[0];
    for (int l = 1; l < 16; ++l) {
      lo = std::min(lo, mn[l]);
      hi = std::max(hi, mx[l]);
    }
    const SearchRange sr = searchRange(static_cast<std::uint16_t>(lo) ^ 0x8000u, static_cast<std::uint16_t>(hi) ^ 0x8000u);
    __m256i res = _mm256_set1_epi16(static_cast<std::int16_t>(sr.prefix));
    if (sr.bits > 0) {
      // n per lane, then m + 1 = n/2 + 1.
      __m256i n0 = _mm256_set1_epi16(static_cast<std::int16_t>(full ? kk * kk : 0)), n1 = _mm256_setzero_si256();
      for (int dy = 0; dy < (full ? 0 : kk); ++dy) {
        const std::int16_t* p = base + dy * stride;
        int dx = 0;
        for (; dx + 1 < kk; dx += 2) {
          n0 = _mm256_sub_epi16(n0, _mm256_cmpgt_epi16(outside, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + dx))));
          n1 = _mm256_sub_epi16(n1, _mm256_cmpgt_epi16(outside, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + dx + 1))));
        }
        if (dx < kk) n0 = _mm256_sub_epi16(n0, _mm256_cmpgt_epi16(outside, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + dx))));
      }
      const __m256i m1 = _mm256_add_epi16(_mm256_srli_epi16(_mm256_add_epi16(n0, n1), 1), one);
      for (int b = sr.bits - 1; b >= 0; --b) {
        const __m256i bit = _mm256_set1_epi16(static_cast<std::int16_t>(1u << b));
        const __m256i cand = _mm256_xor_si256(_mm256_or_si256(res, bit), bias);  // biased candidate t
        __m256i c0 = _mm256_setzero_si256(), c1 = _mm256_setzero_si256();
        for (int dy = 0; dy < kk; ++dy) {
          const std::int16_t* p = base + dy * stride;
          int dx = 0;
          for (; dx + 1 < kk; dx += 2) {
            c0 = _mm256_sub_epi16(c0, _mm256_cmpgt_epi16(cand, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + dx))));
            c1 = _mm256_sub_epi16(c1, _mm256_cmpgt_epi16(cand, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + dx + 1))));
          }
          if (dx < kk) c0 = _mm256_sub_epi16(c0, _mm256_cmpgt_epi16(cand, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + dx))));
        }
        const __m256i keep = _mm256_cmpgt_epi16(m1, _mm256_add_epi16(c0, c1));  // count(values < t) <= m
        res = _mm256_or_si256(res, _mm256_and_si256(keep, bit));
      }
    }
    alignas(32) std::uint16_t r[16];
    _mm256_store_si256(reinterpret_cast<__m256i*>(r), res);
    std::memcpy(out + x0, r, static_cast<std::size_t>(lanes) * sizeof(std::uint16_t));
  }
}

/// The same, 8 pixels per step with SSE2.
template <int K>
void medianRowSse2(const BiasedGrid& g, int k, int row, int cols, std::uint16_t* out) {
  const int kk = K ? K : k;
  const int span = kk - 1;
  const std::ptrdiff_t stride = g.stride;
  const std::uint8_t* centre = g.centre.data() + static_cast<std::size_t>(row) * cols;
  const __m128i outside = _mm_set1_epi16(kOutside);
  const __m128i one = _mm_set1_epi16(1);
  const __m128i bias = _mm_set1_epi16(static_cast<std::int16_t>(0x8000));
  for (int x0 = 0; x0 < cols; x0 += 8) {
    const int lanes = std::min(8, cols - x0);
    bool any = false;
    for (int l = 0; l < lanes; ++l) any = any || centre[x0 + l];
    if (!any) continue;
    const std::int16_t* base = g.v.data() + static_cast<std::ptrdiff_t>(row) * stride + x0;
    __m128i vmin = outside, vmax = _mm_set1_epi16(std::numeric_limits<std::int16_t>::min()), holes = _mm_setzero_si128();
    for (int dy = 0; dy < kk; ++dy) {
      const std::int16_t* p = base + dy * stride;
      for (int c = 0;; c = std::min(c + 8, span)) {
        const __m128i x = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + c));
        const __m128i out = _mm_cmpeq_epi16(x, outside);
        vmin = _mm_min_epi16(vmin, x);
        vmax = _mm_max_epi16(vmax, _mm_xor_si128(x, out));
        holes = _mm_or_si128(holes, out);
        if (c == span) break;
      }
    }
    const bool full = _mm_movemask_epi8(holes) == 0;
    alignas(16) std::int16_t mn[8], mx[8];
    _mm_store_si128(reinterpret_cast<__m128i*>(mn), vmin);
    _mm_store_si128(reinterpret_cast<__m128i*>(mx), vmax);
    std::int16_t lo = mn[0], hi = mx[0];
    for (int l = 1; l < 8; ++l) {
      lo = std::min(lo, mn[l]);
      hi = std::max(hi, mx[l]);
    }
    const SearchRange sr = searchRange(static_cast<std::uint16_t>(lo) ^ 0x8000u, static_cast<std::uint16_t>(hi) ^ 0x8000u);
    __m128i res = _mm_set1_epi16(static_cast<std::int16_t>(sr.prefix));
    if (sr.bits > 0) {
      __m128i n0 = _mm_set1_epi16(static_cast<std::int16_t>(full ? kk * kk : 0)), n1 = _mm_setzero_si128();
      for (int dy = 0; dy < (full ? 0 : kk); ++dy) {
        const std::int16_t* p = base + dy * stride;
        int dx = 0;
        for (; dx + 1 < kk; dx += 2) {
          n0 = _mm_sub_epi16(n0, _mm_cmpgt_epi16(outside, _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + dx))));
          n1 = _mm_sub_epi16(n1, _mm_cmpgt_epi16(outside, _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + dx + 1))));
        }
        if (dx < kk) n0 = _mm_sub_epi16(n0, _mm_cmpgt_epi16(outside, _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + dx))));
      }
      const __m128i m1 = _mm_add_epi16(_mm_srli_epi16(_mm_add_epi16(n0, n1), 1), one);
      for (int b = sr.bits - 1; b >= 0; --b) {
        const __m128i bit = _mm_set1_epi16(static_cast<std::int16_t>(1u << b));
        const __m128i cand = _mm_xor_si128(_mm_or_si128(res, bit), bias);
        __m128i c0 = _mm_setzero_si128(), c1 = _mm_setzero_si128();
        for (int dy = 0; dy < kk; ++dy) {
          const std::int16_t* p = base + dy * stride;
          int dx = 0;
          for (; dx + 1 < kk; dx += 2) {
            c0 = _mm_sub_epi16(c0, _mm_cmpgt_epi16(cand, _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + dx))));
            c1 = _mm_sub_epi16(c1, _mm_cmpgt_epi16(cand, _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + dx + 1))));
          }
          if (dx < kk) c0 = _mm_sub_epi16(c0, _mm_cmpgt_epi16(cand, _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + dx))));
        }
        const __m128i keep = _mm_cmpgt_epi16(m1, _mm_add_epi16(c0, c1));
        res = _mm_or_si128(res, _mm_and_si128(keep, bit));
      }
    }
    alignas(16) std::uint16_t r[8];
    _mm_store_si128(reinterpret_cast<__m128i*>(r), res);
    std::memcpy(out + x0, r, static_cast<std::size_t>(lanes) * sizeof(std::uint16_t));
  }
}

/// The integer kernels over the whole image; false if the image needs the scalar path.
bool medianInteger(const RangeImage& in, int k, FilterKernel use, RangeImage& out) {
  // Reused from call to call on a thread (a pipeline's images are alike): no page faults per image.
  thread_local BiasedGrid g;
  thread_local std::vector<std::uint16_t> med;
  if (!buildGrid(in, k / 2, g)) return false;
  med.assign(static_cast<std::size_t>(in.cols), 0);
  for (int r = 0; r < in.rows; ++r) {
    std::uint16_t* o = med.data();
    if (use == FilterKernel::Avx2) {
      if (k == 3) medianRowAvx2<3>(g, k, r, in.cols, o);
      else if (k == 5) medianRowAvx2<5>(g, k, r, in.cols, o);
      else if (k == 7) medianRowAvx2<7>(g, k, r, in.cols, o);
      else medianRowAvx2<0>(g, k, r, in.cols, o);
    } else {
      if (k == 3) medianRowSse2<3>(g, k, r, in.cols, o);
      else if (k == 5) medianRowSse2<5>(g, k, r, in.cols, o);
      else if (k == 7) medianRowSse2<7>(g, k, r, in.cols, o);
      else medianRowSse2<0>(g, k, r, in.cols, o);
    }
    const std::size_t base = static_cast<std::size_t>(r) * static_cast<std::size_t>(in.cols);
    const std::uint8_t* centre = g.centre.data() + base;
    double* dst = out.range.data() + base;
    for (int c = 0; c < in.cols; ++c)
      if (centre[c]) dst[c] = med[static_cast<std::size_t>(c)];
  }
  return true;
}

/// The wrap check without the median: per pixel whose median is wanted, 1 if |r - median| >= D
/// (all integers), from two counts in one sweep instead of the bitwise search:
/// median <= r - D  <=>  count(values < r - D + 1) >= m + 1, and
/// median >= r + D  <=>  count(values < r + D) <= m, with m = n/2.
template <int K>
__attribute__((target("avx2"))) void wrapRowAvx2(const BiasedGrid& g, int k, int row, int cols, std::uint16_t D,
                                                 std::uint8_t* suspect) {
  const int kk = K ? K : k;
  const int h = kk / 2;
  const std::ptrdiff_t stride = g.stride;
  const std::uint8_t* centre = g.centre.data() + static_cast<std::size_t>(row) * cols;
  const __m256i outside = _mm256_set1_epi16(kOutside);
  const __m256i bias = _mm256_set1_epi16(static_cast<std::int16_t>(0x8000));
  const __m256i vd = _mm256_set1_epi16(static_cast<std::int16_t>(D));
  const __m256i vd1 = _mm256_set1_epi16(static_cast<std::int16_t>(D - 1));
  for (int x0 = 0; x0 < cols; x0 += 16) {
    const int lanes = std::min(16, cols - x0);
    bool any = false;
    for (int l = 0; l < lanes; ++l) any = any || centre[x0 + l];
    if (!any) continue;
    const std::int16_t* base = g.v.data() + static_cast<std::ptrdiff_t>(row) * stride + x0;
    const __m256i r = _mm256_xor_si256(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(base + h * stride + h)), bias);
    const __m256i t1 = _mm256_xor_si256(_mm256_subs_epu16(r, vd1), bias);  // r - D + 1, at least 0
    const __m256i t2 = _mm256_xor_si256(_mm256_adds_epu16(r, vd), bias);   // r + D, at most 65535
    __m256i n = _mm256_setzero_si256(), c1 = n, c2 = n;
    for (int dy = 0; dy < kk; ++dy) {
      const std::int16_t* p = base + dy * stride;
      for (int dx = 0; dx < kk; ++dx) {
        const __m256i x = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + dx));
        n = _mm256_sub_epi16(n, _mm256_cmpgt_epi16(outside, x));
        c1 = _mm256_sub_epi16(c1, _mm256_cmpgt_epi16(t1, x));
        c2 = _mm256_sub_epi16(c2, _mm256_cmpgt_epi16(t2, x));
      }
    }
    const __m256i m = _mm256_srli_epi16(n, 1);
    const __m256i m1 = _mm256_add_epi16(m, _mm256_set1_epi16(1));
    const __m256i sus = _mm256_or_si256(_mm256_cmpgt_epi16(c1, m), _mm256_cmpgt_epi16(m1, c2));
    const unsigned bits = static_cast<unsigned>(_mm256_movemask_epi8(sus));
    for (int l = 0; l < lanes; ++l) suspect[x0 + l] = centre[x0 + l] && ((bits >> (2 * l)) & 1u);
  }
}

/// Wrap suspects of `in` (|range - k x k median| > jump_units) by the AVX2 counts; false if the
/// image needs the median path (not all integers in [0, 65534]).
bool wrapSuspectsAvx2(const RangeImage& in, int k, double jump_units, std::vector<std::uint8_t>& suspect) {
  thread_local BiasedGrid g;
  if (k * k > std::numeric_limits<std::int16_t>::max() || !buildGrid(in, k / 2, g)) return false;
  suspect.assign(in.size(), 0);
  const double D = std::floor(jump_units) + 1;  // |r - median| > jump  <=>  |r - median| >= D
  if (D > 65535) return true;                    // no 16-bit values are that far apart
  const auto d = static_cast<std::uint16_t>(D);
  for (int r = 0; r < in.rows; ++r) {
    std::uint8_t* o = suspect.data() + static_cast<std::size_t>(r) * static_cast<std::size_t>(in.cols);
    if (k == 7) wrapRowAvx2<7>(g, k, r, in.cols, d, o);
    else wrapRowAvx2<0>(g, k, r, in.cols, d, o);
  }
  return true;
}

#endif  // RANGENAV_FILTER_X86

}  // namespace

void medianFilter(const RangeImage& image, int k, RangeImage& out, FilterKernel kernel) {
  if (k < 1 || k % 2 == 0) throw ConfigError("median: window k must be odd and >= 1, got " + std::to_string(k));
  image.checkConsistent("median filter input");
  const FilterKernel use = resolveFilterKernel(kernel);
  if (&out != &image) out = image;
  if (k == 1 || image.size() == 0) return;
  // pcl::MedianFilter, whose results these are, calls a cloud organized only when height > 1.
  if (image.rows == 1) throw InputError("median: the image has a single row; a k x k median needs rows > 1");
  const RangeImage* src = &image;
  RangeImage copy;
  if (&out == &image) {
    copy = image;
    src = &copy;
  }
#if RANGENAV_FILTER_X86
  // 16-bit counts: windows of up to 181 x 181 values.
  if (use != FilterKernel::Scalar && k * k <= std::numeric_limits<std::int16_t>::max() && medianInteger(*src, k, use, out))
    return;
#endif
  medianScalar(*src, k, out);
}

RangeImage medianFilter(const RangeImage& image, int k, FilterKernel kernel) {
  RangeImage out;
  medianFilter(image, k, out, kernel);
  return out;
}

RangeGateResult rangeGate(const RangeImage& image, const RangeGateOptions& o, FilterKernel kernel) {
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
    RangeImage& out = g.image;
    std::vector<std::uint8_t> suspect;
    bool counted = false;
#if RANGENAV_FILTER_X86
    counted = resolveFilterKernel(kernel) == FilterKernel::Avx2 && wrapSuspectsAvx2(out, o.wrap_window, o.wrap_jump_units, suspect);
#endif
    if (!counted) {
      const RangeImage med = medianFilter(out, o.wrap_window, kernel);
      suspect.assign(image.size(), 0);
      for (std::size_t i = 0; i < image.size(); ++i)
        suspect[i] = out.valid[i] && std::fabs(out.range[i] - med.range[i]) > o.wrap_jump_units;
    }
    for (std::size_t i = 0; i < image.size(); ++i)
      if (suspect[i]) {
        g.mask[i] = GateReason::WrapSuspect;
        out.valid[i] = 0;
        ++g.wrap_suspects;
      }
  }
  return g;
}

}  // namespace rangenav
