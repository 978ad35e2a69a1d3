/// \file OrganizedPlanes.cpp
/// Organized plane extraction on the pixel grid (the method of pcl::IntegralImageNormalEstimation
/// with COVARIANCE_MATRIX and pcl::OrganizedMultiPlaneSegmentation, see OrganizedPlanes.hpp):
///   1. depth-edge map and its chamfer distance map (the smoothing window shrinks near edges);
///   2. per pixel the window covariance from integral images, kept as a few rolling rows;
///   3. the smallest eigenvector by Halley's method on the characteristic cubic (no trigonometry;
///      four windows at a time in AVX2 lanes, or scalar), flipped towards the sensor, and the plane
///      offset d = p . n; pairs whose region test lies within rounding of its threshold get
///      pcl::eigen33's normals, so that step 4 decides as on PCL's;
///   4. union-find regions over the 4-neighbour pairs whose normals and offsets agree;
///   5. regions larger than min_points whose curvature is below PCL's 0.001, refit by least squares
///      (one pass of shifted double sums; the planes agree with refitPlane's to rounding).
/// Compiled without floating-point contraction (CMakeLists.txt) so that the float steps PCL takes
/// round the same way here. The AVX2 kernel (function target attributes, chosen at run time) runs
/// steps 1-4 in vector lanes, across the nine sums of an integral entry or across pixels, with the
/// scalar code's operations in the scalar code's order per pixel (so the same rounding); only the
/// solver's stopping rule differs (tests/filters/test_organized_planes_kernels.cpp compares the
/// two pixel by pixel).
#include "filters/OrganizedPlanes.hpp"

#include <pcl/common/eigen.h>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

#include "core/Error.hpp"
#include "core/Geometry.hpp"
#include "filters/CloudFilters.hpp"
#include "filters/RangeFilters.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define RANGENAV_PLANES_X86 1
#else
#define RANGENAV_PLANES_X86 0
#endif

namespace rangenav {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
/// pcl::OrganizedMultiPlaneSegmentation's default maximum_curvature_.
constexpr float kMaxRegionCurvature = 0.001f;
/// Windows whose two smallest eigenvalues are closer than this (matrix scaled to max |a_ij| = 1)
/// go to pcl::eigen33: there its float result is sensitive to rounding, and ours would not match.
constexpr double kMinEigenGap = 0.01;

/// Eigen's Vector3f::dot, in its order of operations: a0 b0 + (a1 b1 + a2 b2).
inline float dot3(float a0, float a1, float a2, float b0, float b1, float b2) { return a0 * b0 + (a1 * b1 + a2 * b2); }

/// One entry of the integral images: first-order sums x, y, z, second-order sums xx, xy, xz, yy,
/// yz, zz (PCL's IntegralImage2D<float, 3> layout, in double), s[9] the count of finite points (an
/// integer, exact in double), s[10], s[11] zero: three AVX2 registers.
struct alignas(32) IntegralEntry {
  double s[12];
};

/// A batch of window covariances {a00, a01, a02, a11, a12, a22} (one array per entry) and the
/// smallest eigenvectors found for them.
struct CovBatch {
  std::vector<double> a[6];
  std::vector<float> n[3];
  std::vector<std::uint8_t> ok;  ///< 0: ill-conditioned or not converged, use pcl::eigen33
  std::size_t size = 0;
  void reset(std::size_t cap) {
    size = 0;
    if (ok.size() >= cap) return;
    for (auto& v : a) v.resize(cap);
    for (auto& v : n) v.resize(cap);
    ok.resize(cap);
  }
};

/// Halley steps on the characteristic cubic x^3 - c2 x^2 + c1 x - c0 started left of its
/// smallest root; a step below kStepDone (matrix scaled to max |a_ij| = 1) leaves an error of
/// order step^3 / gap^2 < 1e-12.
constexpr double kStepDone = 1e-5;
constexpr int kVectorIterations = 5;  ///< most steps in the AVX2 lanes; unconverged lanes go scalar
/// Smallest root or c0 this close to 0 (scaled): PCL's float solve may or may not clamp to 0.
constexpr double kPclZeroBand = 1e-6;

/// The smallest eigenvector of one matrix of the batch, as pcl::eigen33(mat, value, vector)
/// returns it up to rounding: the largest cross product of two rows of (A - lambda_min I),
/// normalised. Returns false when ill-conditioned (then pcl::eigen33 decides).
bool smallestEigenvectorScalar(const double in[6], float out[3]) {
  double scale = 0.0;
  for (int k = 0; k < 6; ++k) scale = std::max(scale, std::fabs(in[k]));
  if (!(scale > static_cast<double>(std::numeric_limits<float>::min())) || !std::isfinite(scale)) return false;
  const double inv = 1.0 / scale;
  const double a00 = in[0] * inv, a01 = in[1] * inv, a02 = in[2] * inv, a11 = in[3] * inv, a12 = in[4] * inv,
               a22 = in[5] * inv;
  const double c2 = a00 + a11 + a22;
  const double c1 = a00 * a11 - a01 * a01 + a00 * a22 - a02 * a02 + a11 * a22 - a12 * a12;
  const double c0 = a00 * (a11 * a22 - a12 * a12) - a01 * (a01 * a22 - a12 * a02) + a02 * (a01 * a12 - a11 * a02);
  // Start: 0 when every root is positive (Descartes' rule of signs), else the Wolkowicz-Styan
  // lower bound mean - sqrt(2) sd, which also lies left of the inflection point c2 / 3.
  const double mean = c2 / 3.0;
  const double sq = a00 * a00 + a11 * a11 + a22 * a22 + 2.0 * (a01 * a01 + a02 * a02 + a12 * a12);
  const double lower = mean - std::sqrt(2.0 * std::max(0.0, sq / 3.0 - mean * mean));
  double x = c0 > 0 && c1 > 0 ? std::max(0.0, lower) : lower;
  bool done = false;
  for (int it = 0; it < 60 && !done; ++it) {
    const double p = ((x - c2) * x + c1) * x - c0;
    const double dp = (3.0 * x - 2.0 * c2) * x + c1;
    const double ddp = 6.0 * x - 2.0 * c2;
    const double den = 2.0 * dp * dp - p * ddp;
    if (!(dp > 0) || !(den > 0)) break;
    const double step = -2.0 * p * dp / den;
    x += step;
    done = std::fabs(step) <= kStepDone;
  }
  if (!done) return false;
  // Gap to the middle eigenvalue: the other two roots have sum c2 - x and product c1 - x (c2 - x).
  const double sum = c2 - x, prod = c1 - x * sum;
  const double mid = 0.5 * (sum - std::sqrt(std::max(0.0, sum * sum - 4.0 * prod)));
  if (!(mid - x >= kMinEigenGap)) return false;
  // pcl::computeRoots takes 0 for the smallest root when it comes out <= 0 or when |c0| < float
  // epsilon; where its float rounding could go either way, pcl::eigen33 decides.
  if (std::fabs(x) < kPclZeroBand || std::fabs(c0) < kPclZeroBand) return false;
  if (x < 0) x = 0;
  const double b00 = a00 - x, b11 = a11 - x, b22 = a22 - x;
  // Rows r0 = (b00, a01, a02), r1 = (a01, b11, a12), r2 = (a02, a12, b22): r0 x r1, r0 x r2, r1 x r2.
  const double c[3][3] = {{a01 * a12 - a02 * b11, a02 * a01 - b00 * a12, b00 * b11 - a01 * a01},
                          {a01 * b22 - a02 * a12, a02 * a02 - b00 * b22, b00 * a12 - a01 * a02},
                          {b11 * b22 - a12 * a12, a12 * a02 - a01 * b22, a01 * a12 - b11 * a02}};
  double l[3];
  for (int k = 0; k < 3; ++k) l[k] = c[k][0] * c[k][0] + c[k][1] * c[k][1] + c[k][2] * c[k][2];
  const int best = l[0] >= l[1] ? (l[0] >= l[2] ? 0 : 2) : (l[1] >= l[2] ? 1 : 2);
  if (!(l[best] > 0)) return false;
  const double il = 1.0 / std::sqrt(l[best]);
  for (int k = 0; k < 3; ++k) out[k] = static_cast<float>(c[best][k] * il);
  return true;
}

void solveBatchScalar(CovBatch& b, std::size_t from) {
  for (std::size_t k = from; k < b.size; ++k) {
    const double in[6] = {b.a[0][k], b.a[1][k], b.a[2][k], b.a[3][k], b.a[4][k], b.a[5][k]};
    float out[3];
    b.ok[k] = smallestEigenvectorScalar(in, out);
    for (int j = 0; j < 3; ++j) b.n[j][k] = out[j];
  }
}

#if RANGENAV_PLANES_X86
__attribute__((target("avx2"))) inline __m256d msub(__m256d p, __m256d q, __m256d r, __m256d t) {
  return _mm256_sub_pd(_mm256_mul_pd(p, q), _mm256_mul_pd(r, t));
}
__attribute__((target("avx2"))) inline __m256d len2(__m256d u, __m256d v, __m256d w) {
  return _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(u, u), _mm256_mul_pd(v, v)), _mm256_mul_pd(w, w));
}

/// Four windows in the AVX2 solver: the scaled matrix, its characteristic cubic, the iterate.
struct SolveLanes {
  __m256d a00, a01, a02, a11, a12, a22, c0, c1, c2, x;
  __m256d good;      ///< not rejected (scale, real steps, gap)
  __m256d accepted;  ///< converged
};

/// The eigenvector of the four lanes for the eigenvalue x (clamped at 0): the longest row of
/// the cofactor matrix of A - x I, normalised, as in the scalar solver. Lanes whose row has no
/// length drop out of `good`.
__attribute__((target("avx2"), always_inline)) inline void cofactorEigenvector(__m256d a00, __m256d a01, __m256d a02,
                                                                               __m256d a11, __m256d a12, __m256d a22,
                                                                               __m256d& x, __m256d& good, __m256d& v0,
                                                                               __m256d& v1, __m256d& v2) {
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0);
  x = _mm256_max_pd(x, zero);
  const __m256d b00 = _mm256_sub_pd(a00, x), b11 = _mm256_sub_pd(a11, x), b22 = _mm256_sub_pd(a22, x);
  const __m256d c00 = msub(a01, a12, a02, b11), c01 = msub(a02, a01, b00, a12), c02 = msub(b00, b11, a01, a01);
  const __m256d c10 = msub(a01, b22, a02, a12), c11 = msub(a02, a02, b00, b22), c12 = msub(b00, a12, a01, a02);
  const __m256d c20 = msub(b11, b22, a12, a12), c21 = msub(a12, a02, a01, b22), c22 = msub(a01, a12, b11, a02);
  const __m256d l0 = len2(c00, c01, c02), l1 = len2(c10, c11, c12), l2 = len2(c20, c21, c22);
  // best = l0 >= l1 ? (l0 >= l2 ? 0 : 2) : (l1 >= l2 ? 1 : 2), as in the scalar solver.
  const __m256d take0 = _mm256_and_pd(_mm256_cmp_pd(l0, l1, _CMP_GE_OQ), _mm256_cmp_pd(l0, l2, _CMP_GE_OQ));
  const __m256d take1 = _mm256_andnot_pd(_mm256_cmp_pd(l0, l1, _CMP_GE_OQ), _mm256_cmp_pd(l1, l2, _CMP_GE_OQ));
  v0 = _mm256_blendv_pd(_mm256_blendv_pd(c20, c10, take1), c00, take0);
  v1 = _mm256_blendv_pd(_mm256_blendv_pd(c21, c11, take1), c01, take0);
  v2 = _mm256_blendv_pd(_mm256_blendv_pd(c22, c12, take1), c02, take0);
  const __m256d lb = _mm256_blendv_pd(_mm256_blendv_pd(l2, l1, take1), l0, take0);
  good = _mm256_and_pd(good, _mm256_cmp_pd(lb, zero, _CMP_GT_OQ));
  const __m256d il = _mm256_div_pd(one, _mm256_sqrt_pd(_mm256_blendv_pd(one, lb, good)));
  v0 = _mm256_mul_pd(v0, il), v1 = _mm256_mul_pd(v1, il), v2 = _mm256_mul_pd(v2, il);
}

/// Scales the four windows' entries, forms the characteristic cubic and the start point of the
/// iteration (the set-up both AVX2 solvers share, the same operations per lane as the scalar one).
__attribute__((target("avx2"), always_inline)) inline void cubicStart(SolveLanes& L, __m256d a00, __m256d a01, __m256d a02,
                                                                      __m256d a11, __m256d a12, __m256d a22) {
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0), two = _mm256_set1_pd(2.0),
                third = _mm256_set1_pd(1.0 / 3.0);
  const __m256d absmask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
  const __m256d fmin = _mm256_set1_pd(static_cast<double>(std::numeric_limits<float>::min()));
  const __m256d fmax = _mm256_set1_pd(std::numeric_limits<double>::max());
  __m256d scale = _mm256_max_pd(_mm256_max_pd(_mm256_and_pd(a00, absmask), _mm256_and_pd(a01, absmask)),
                                _mm256_max_pd(_mm256_and_pd(a02, absmask), _mm256_and_pd(a11, absmask)));
  scale = _mm256_max_pd(scale, _mm256_max_pd(_mm256_and_pd(a12, absmask), _mm256_and_pd(a22, absmask)));
  L.good = _mm256_and_pd(_mm256_cmp_pd(scale, fmin, _CMP_GT_OQ), _mm256_cmp_pd(scale, fmax, _CMP_LE_OQ));
  const __m256d inv = _mm256_div_pd(one, _mm256_blendv_pd(one, scale, L.good));
  a00 = _mm256_mul_pd(a00, inv), a01 = _mm256_mul_pd(a01, inv), a02 = _mm256_mul_pd(a02, inv);
  a11 = _mm256_mul_pd(a11, inv), a12 = _mm256_mul_pd(a12, inv), a22 = _mm256_mul_pd(a22, inv);
  const __m256d c2 = _mm256_add_pd(_mm256_add_pd(a00, a11), a22);
  __m256d c1 = _mm256_sub_pd(_mm256_mul_pd(a00, a11), _mm256_mul_pd(a01, a01));
  c1 = _mm256_sub_pd(_mm256_add_pd(c1, _mm256_mul_pd(a00, a22)), _mm256_mul_pd(a02, a02));
  c1 = _mm256_sub_pd(_mm256_add_pd(c1, _mm256_mul_pd(a11, a22)), _mm256_mul_pd(a12, a12));
  const __m256d m0 = _mm256_sub_pd(_mm256_mul_pd(a11, a22), _mm256_mul_pd(a12, a12));
  const __m256d m1 = _mm256_sub_pd(_mm256_mul_pd(a01, a22), _mm256_mul_pd(a12, a02));
  const __m256d m2 = _mm256_sub_pd(_mm256_mul_pd(a01, a12), _mm256_mul_pd(a11, a02));
  const __m256d c0 = _mm256_add_pd(_mm256_sub_pd(_mm256_mul_pd(a00, m0), _mm256_mul_pd(a01, m1)), _mm256_mul_pd(a02, m2));
  const __m256d mean = _mm256_mul_pd(c2, third);
  __m256d sq = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(a00, a00), _mm256_mul_pd(a11, a11)), _mm256_mul_pd(a22, a22));
  const __m256d off = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(a01, a01), _mm256_mul_pd(a02, a02)), _mm256_mul_pd(a12, a12));
  sq = _mm256_add_pd(sq, _mm256_mul_pd(two, off));
  const __m256d var = _mm256_max_pd(zero, _mm256_sub_pd(_mm256_mul_pd(sq, third), _mm256_mul_pd(mean, mean)));
  const __m256d lower = _mm256_sub_pd(mean, _mm256_sqrt_pd(_mm256_mul_pd(two, var)));
  const __m256d positive = _mm256_and_pd(_mm256_cmp_pd(c0, zero, _CMP_GT_OQ), _mm256_cmp_pd(c1, zero, _CMP_GT_OQ));
  L.x = _mm256_blendv_pd(lower, _mm256_max_pd(zero, lower), positive);
  L.a00 = a00, L.a01 = a01, L.a02 = a02, L.a11 = a11, L.a12 = a12, L.a22 = a22;
  L.c0 = c0, L.c1 = c1, L.c2 = c2;
  L.accepted = zero;
}

/// The same in four double lanes: kVectorIterations Halley steps from the same start; lanes that
/// have not converged by then, or are ill-conditioned, are redone by the scalar solver.
__attribute__((target("avx2"))) void solveBatchAvx2(CovBatch& b) {
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0), two = _mm256_set1_pd(2.0),
                three = _mm256_set1_pd(3.0), six = _mm256_set1_pd(6.0);
  const __m256d absmask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
  const __m256d fmax = _mm256_set1_pd(std::numeric_limits<double>::max());
  const __m256d done_t = _mm256_set1_pd(kStepDone), gap_t = _mm256_set1_pd(kMinEigenGap);
  std::size_t k = 0;
  for (; k + 4 <= b.size; k += 4) {
    __m256d a00 = _mm256_loadu_pd(&b.a[0][k]), a01 = _mm256_loadu_pd(&b.a[1][k]), a02 = _mm256_loadu_pd(&b.a[2][k]),
            a11 = _mm256_loadu_pd(&b.a[3][k]), a12 = _mm256_loadu_pd(&b.a[4][k]), a22 = _mm256_loadu_pd(&b.a[5][k]);
    SolveLanes L;
    cubicStart(L, a00, a01, a02, a11, a12, a22);
    a00 = L.a00, a01 = L.a01, a02 = L.a02, a11 = L.a11, a12 = L.a12, a22 = L.a22;
    const __m256d c0 = L.c0, c1 = L.c1, c2 = L.c2;
    __m256d good = L.good, x = L.x;
    __m256d step = fmax;
    __m256d accepted = zero;
    for (int it = 0; it < kVectorIterations; ++it) {
      const __m256d p = _mm256_sub_pd(_mm256_mul_pd(_mm256_add_pd(_mm256_mul_pd(_mm256_sub_pd(x, c2), x), c1), x), c0);
      const __m256d dp = _mm256_add_pd(_mm256_mul_pd(_mm256_sub_pd(_mm256_mul_pd(three, x), _mm256_mul_pd(two, c2)), x), c1);
      const __m256d ddp = _mm256_sub_pd(_mm256_mul_pd(six, x), _mm256_mul_pd(two, c2));
      const __m256d den = _mm256_sub_pd(_mm256_mul_pd(two, _mm256_mul_pd(dp, dp)), _mm256_mul_pd(p, ddp));
      const __m256d live = _mm256_and_pd(_mm256_cmp_pd(dp, zero, _CMP_GT_OQ), _mm256_cmp_pd(den, zero, _CMP_GT_OQ));
      good = _mm256_and_pd(good, live);
      step = _mm256_div_pd(_mm256_mul_pd(_mm256_mul_pd(_mm256_set1_pd(-2.0), p), dp), _mm256_blendv_pd(one, den, live));
      step = _mm256_and_pd(step, live);
      x = _mm256_add_pd(x, step);
      if (it == 0) continue;
      // Halley leaves an error of about step^3 / gap^2, which moves the eigenvector by about
      // (step / gap)^3: accept once that is below 1e-8 (or the plain kStepDone).
      const __m256d s_ = _mm256_sub_pd(c2, x);
      const __m256d pr = _mm256_sub_pd(c1, _mm256_mul_pd(x, s_));
      const __m256d di = _mm256_max_pd(zero, _mm256_sub_pd(_mm256_mul_pd(s_, s_), _mm256_mul_pd(_mm256_set1_pd(4.0), pr)));
      const __m256d gap = _mm256_sub_pd(_mm256_mul_pd(_mm256_set1_pd(0.5), _mm256_sub_pd(s_, _mm256_sqrt_pd(di))), x);
      const __m256d astep = _mm256_and_pd(step, absmask);
      accepted = _mm256_or_pd(_mm256_cmp_pd(astep, _mm256_mul_pd(_mm256_set1_pd(2e-3), gap), _CMP_LE_OQ),
                              _mm256_cmp_pd(astep, done_t, _CMP_LE_OQ));
      if (_mm256_movemask_pd(_mm256_or_pd(accepted, _mm256_xor_pd(good, _mm256_castsi256_pd(_mm256_set1_epi64x(-1))))) == 0xF) break;
    }
    good = _mm256_and_pd(good, accepted);
    const __m256d sum = _mm256_sub_pd(c2, x);
    const __m256d prod = _mm256_sub_pd(c1, _mm256_mul_pd(x, sum));
    const __m256d disc = _mm256_max_pd(zero, _mm256_sub_pd(_mm256_mul_pd(sum, sum), _mm256_mul_pd(_mm256_set1_pd(4.0), prod)));
    const __m256d mid = _mm256_mul_pd(_mm256_set1_pd(0.5), _mm256_sub_pd(sum, _mm256_sqrt_pd(disc)));
    good = _mm256_and_pd(good, _mm256_cmp_pd(_mm256_sub_pd(mid, x), gap_t, _CMP_GE_OQ));
    const __m256d band = _mm256_set1_pd(kPclZeroBand);
    good = _mm256_and_pd(good, _mm256_cmp_pd(_mm256_and_pd(x, absmask), band, _CMP_GE_OQ));
    good = _mm256_and_pd(good, _mm256_cmp_pd(_mm256_and_pd(c0, absmask), band, _CMP_GE_OQ));
    __m256d v0, v1, v2;
    cofactorEigenvector(a00, a01, a02, a11, a12, a22, x, good, v0, v1, v2);
    _mm_storeu_ps(&b.n[0][k], _mm256_cvtpd_ps(v0));
    _mm_storeu_ps(&b.n[1][k], _mm256_cvtpd_ps(v1));
    _mm_storeu_ps(&b.n[2][k], _mm256_cvtpd_ps(v2));
    const int mask = _mm256_movemask_pd(good);
    for (int j = 0; j < 4; ++j) b.ok[k + static_cast<std::size_t>(j)] = (mask >> j) & 1;
  }
  solveBatchScalar(b, k);
  // Lanes that did not converge in the fixed steps: the scalar solver (which iterates on).
  for (std::size_t j = 0; j < k; ++j)
    if (!b.ok[j]) {
      const double in[6] = {b.a[0][j], b.a[1][j], b.a[2][j], b.a[3][j], b.a[4][j], b.a[5][j]};
      float out[3];
      b.ok[j] = smallestEigenvectorScalar(in, out);
      for (int q = 0; q < 3; ++q) b.n[q][j] = out[q];
    }
}
#endif

/// pcl::eigen33 on the float matrix {a00, a01, a02, a11, a12, a22} (PCL's result exactly).
void pclEigenvector(const float a[6], float out[3]) {
  Eigen::Matrix3f cov;
  cov << a[0], a[1], a[2], a[1], a[3], a[4], a[2], a[4], a[5];
  float value = 0.0f;
  Eigen::Vector3f v;
  pcl::eigen33(cov, value, v);
  out[0] = v[0];
  out[1] = v[1];
  out[2] = v[2];
}

/// Scratch of one extraction, kept per thread.
struct Workspace {
  std::vector<std::uint8_t> depth_change;
  std::vector<float> distance;
  std::vector<IntegralEntry> ring;  // rolling integral-image rows, ring_rows x (cols + 1)
  std::vector<float> nx, ny, nz, d;  // normal and plane offset per pixel, NaN where none
  std::vector<float> l1;             // |x| + |y| + |z| of the pixels that have a normal
  std::vector<float> tz;             // distance_threshold z^2 of the pixels that have a normal [m]
  std::vector<float> cv8;            // AVX2 path: one row's window covariances, 8 floats each
  std::vector<std::int32_t> retry;   // AVX2 path: batch entries the scalar solver redoes
  std::vector<std::uint8_t> join;    // AVX2 path: bit 0 joins the left, bit 1 the upper neighbour
  std::vector<std::array<float, 6>> cov;  // window covariance per pixel (PCL's float values)
  std::vector<std::uint8_t> exact;   // 1: the normal is pcl::eigen33's
  std::vector<std::int32_t> batch_pixel;
  std::vector<std::size_t> recheck;
  std::vector<std::uint8_t> near_left, near_up;  // one row's pairs within the rounding margins
  CovBatch batch;
  float dist_t = 0.0f;               // options.distance_threshold_m as float [m]
  std::vector<std::int32_t> parent;  // union-find over region labels
  std::vector<std::int32_t> label;   // per pixel, -1 where invalid
  std::vector<std::int32_t> root_size, root_start, members;
};

Workspace& workspace() {
  thread_local Workspace ws;
  return ws;
}

std::int32_t findRoot(std::vector<std::int32_t>& parent, std::int32_t i) {
  std::int32_t r = i;
  while (parent[static_cast<std::size_t>(r)] != r) r = parent[static_cast<std::size_t>(r)];
  while (parent[static_cast<std::size_t>(i)] != r) {
    const std::int32_t next = parent[static_cast<std::size_t>(i)];
    parent[static_cast<std::size_t>(i)] = r;
    i = next;
  }
  return r;
}

/// Margins of the region tests within which our normal and pcl::eigen33's could decide
/// differently (ours is accurate to about 1e-10; PCL's float solve was seen up to 3e-4 off the
/// true eigenvector on the windows we accept, and a dot product of two nearby normals moves by
/// about that times their angle): such pairs get pcl::eigen33 normals on both pixels.
constexpr float kDotMargin = 1e-4f;     ///< on n_i . n_j against cos(angle)
constexpr float kOffsetMargin = 1e-3f;  ///< per metre of |p_i| + |p_j|, on |d_i - d_j| against t z^2
constexpr float kFlipMargin = 1e-3f;    ///< per metre of |p|, on the sign of (0 - p) . n

/// Stores normal n of pixel i, flipped towards the sensor at the origin (PCL's
/// flipNormalTowardsViewpoint), and its plane offset. A flip too close to call with our
/// rounding goes to pcl::eigen33.
inline void setNormal(const OrganizedCloud& cloud, Workspace& ws, std::size_t i, float n0, float n1, float n2, bool exact = false) {
  const CloudPoint& p = cloud.points[i];
  const float vx = 0.0f - p.x, vy = 0.0f - p.y, vz = 0.0f - p.z;
  const float cos_theta = vx * n0 + vy * n1 + vz * n2;
  const float l1 = std::fabs(p.x) + std::fabs(p.y) + std::fabs(p.z);
  ws.l1[i] = l1;
  ws.tz[i] = ws.dist_t * (p.z * p.z);
  if (!exact && std::fabs(cos_theta) < kFlipMargin * l1) {
    float e[3];
    pclEigenvector(ws.cov[i].data(), e);
    setNormal(cloud, ws, i, e[0], e[1], e[2], true);
    return;
  }
  if (cos_theta < 0) {
    n0 = -n0;
    n1 = -n1;
    n2 = -n2;
  }
  ws.nx[i] = n0;
  ws.ny[i] = n1;
  ws.nz[i] = n2;
  ws.d[i] = dot3(p.x, p.y, p.z, n0, n1, n2);
  ws.exact[i] = exact;
}

/// Pixel i's normal from pcl::eigen33 on its window covariance.
void setExactNormal(const OrganizedCloud& cloud, Workspace& ws, std::size_t i) {
  float e[3];
  pclEigenvector(ws.cov[i].data(), e);
  setNormal(cloud, ws, i, e[0], e[1], e[2], true);
}

#if RANGENAV_PLANES_X86
/// Integral row k from row k - 1 (prev) and pixel row k - 1 (data): the scalar computeRow's
/// operations on the nine sums and the count, in three AVX2 registers per entry (same order, so
/// the same rounding).
__attribute__((target("avx2"))) void integralRowAvx2(IntegralEntry* cur, const IntegralEntry* prev, const CloudPoint* data,
                                                     int W) {
  const __m256d zero = _mm256_setzero_pd();
  const __m256i bidx = _mm256_setr_epi32(0, 1, 2, 0, 1, 2, 1, 2);
  const __m256i aidx = _mm256_setr_epi32(0, 0, 0, 0, 0, 0, 1, 1);
  const __m256 ones = _mm256_set1_ps(1.0f);
  __m256d c0 = zero, c1 = zero, c2 = zero;  // cur[c]
  _mm256_store_pd(cur[0].s, zero);
  _mm256_store_pd(cur[0].s + 4, zero);
  _mm256_store_pd(cur[0].s + 8, zero);
  __m256d q0 = _mm256_load_pd(prev[0].s), q1 = _mm256_load_pd(prev[0].s + 4), q2 = _mm256_load_pd(prev[0].s + 8);
  for (int c = 0; c < W; ++c) {
    const double* pn = prev[c + 1].s;
    const __m256d p0 = _mm256_load_pd(pn), p1 = _mm256_load_pd(pn + 4), p2 = _mm256_load_pd(pn + 8);
    // prev[c + 1] + cur[c] - prev[c]
    c0 = _mm256_sub_pd(_mm256_add_pd(p0, c0), q0);
    c1 = _mm256_sub_pd(_mm256_add_pd(p1, c1), q1);
    c2 = _mm256_sub_pd(_mm256_add_pd(p2, c2), q2);
    const float x = data[c].x, y = data[c].y, z = data[c].z;
    if (std::isfinite(x + (y + z))) {
      const __m256 pt = _mm256_broadcast_ps(reinterpret_cast<const __m128*>(&data[c]));
      // (1, 1, 1, x, x, x, y, y) * (x, y, z, x, y, z, y, z): x, y, z and the float products.
      const __m256 prod = _mm256_mul_ps(_mm256_blend_ps(ones, _mm256_permutevar8x32_ps(pt, aidx), 0xF8),
                                        _mm256_permutevar8x32_ps(pt, bidx));
      c0 = _mm256_add_pd(c0, _mm256_cvtps_pd(_mm256_castps256_ps128(prod)));
      c1 = _mm256_add_pd(c1, _mm256_cvtps_pd(_mm256_extractf128_ps(prod, 1)));
      const float zz = z * z;
      c2 = _mm256_add_pd(c2, _mm256_setr_pd(static_cast<double>(zz), 1.0, 0.0, 0.0));
    }
    double* e = cur[c + 1].s;
    _mm256_store_pd(e, c0);
    _mm256_store_pd(e + 4, c1);
    _mm256_store_pd(e + 8, c2);
    q0 = p0, q1 = p1, q2 = p2;
  }
}

/// The four integral-image entries of pixel i's window (column c; rows[j] is integral row
/// r - max_half + j): the window sum is b1 + t0 - t1 - b0, in that order. False where the pixel
/// gets no window: its point is not finite, or its smoothing window is 2 pixels or less.
struct WindowCorners {
  const double *t0, *t1, *b0, *b1;
};
inline bool pixelWindow(const IntegralEntry* const* rows, std::size_t max_half, const CloudPoint* pts,
                        const float* dist, float smoothing, std::size_t i, int c, WindowCorners& w) {
  if (!std::isfinite(pts[i].z)) return false;
  const float sm = std::min(dist[i], smoothing);
  if (!(sm > 2.0f)) return false;
  const int s = static_cast<int>(sm), h = s / 2;
  const IntegralEntry* top = rows[max_half - static_cast<std::size_t>(h)];
  const IntegralEntry* bottom = rows[max_half - static_cast<std::size_t>(h) + static_cast<std::size_t>(s)];
  w.t0 = top[c - h].s, w.t1 = top[c - h + s].s, w.b0 = bottom[c - h].s, w.b1 = bottom[c - h + s].s;
  return true;
}

/// One row's windows (the scalar loop of step 3, the same operations per pixel): the window sums
/// in double, converted to float, and PCL's float covariance; stored in ws.cov and, 8 floats per
/// entry, in ws.cv8 with the pixel in ws.batch_pixel. Returns the entries.
__attribute__((target("avx2"))) std::size_t windowRowAvx2(const IntegralEntry* const* rows, std::size_t max_half,
                                                          const CloudPoint* pts, const float* dist, float smoothing, int r,
                                                          int border, int W, Workspace& ws) {
  const __m256i ia = _mm256_setr_epi32(0, 0, 0, 1, 1, 2, 0, 0);
  const __m256i ib = _mm256_setr_epi32(0, 1, 2, 1, 2, 2, 0, 0);
  const __m256i is = _mm256_setr_epi32(3, 4, 5, 6, 7, 0, 0, 0);
  float* out = ws.cv8.data();
  std::int32_t* pix = ws.batch_pixel.data();
  std::size_t k = 0;
  for (int c = border; c < W - border; ++c) {
    const std::size_t i = static_cast<std::size_t>(r) * W + c;
    WindowCorners w;
    if (!pixelWindow(rows, max_half, pts, dist, smoothing, i, c, w)) continue;
    const double *t0 = w.t0, *t1 = w.t1, *b0 = w.b0, *b1 = w.b1;
    // b1 + t0 - t1 - b0
    const __m256d v2 = _mm256_sub_pd(
        _mm256_sub_pd(_mm256_add_pd(_mm256_load_pd(b1 + 8), _mm256_load_pd(t0 + 8)), _mm256_load_pd(t1 + 8)),
        _mm256_load_pd(b0 + 8));
    const double count = _mm_cvtsd_f64(_mm_unpackhi_pd(_mm256_castpd256_pd128(v2), _mm256_castpd256_pd128(v2)));
    if (count == 0) continue;
    const __m256d v0 = _mm256_sub_pd(
        _mm256_sub_pd(_mm256_add_pd(_mm256_load_pd(b1), _mm256_load_pd(t0)), _mm256_load_pd(t1)), _mm256_load_pd(b0));
    const __m256d v1 = _mm256_sub_pd(
        _mm256_sub_pd(_mm256_add_pd(_mm256_load_pd(b1 + 4), _mm256_load_pd(t0 + 4)), _mm256_load_pd(t1 + 4)),
        _mm256_load_pd(b0 + 4));
    const __m256 f = _mm256_set_m128(_mm256_cvtpd_ps(v1), _mm256_cvtpd_ps(v0));  // sum[0..7]
    const __m256 s8 = _mm256_broadcastss_ps(_mm256_cvtpd_ps(v2));                 // sum[8]
    const __m256 fc = _mm256_set1_ps(static_cast<float>(count));
    // {sum[3..8]} - ({sum0 sum0, sum0 sum1, sum0 sum2, sum1 sum1, sum1 sum2, sum2 sum2}) / count
    const __m256 sq = _mm256_blend_ps(_mm256_permutevar8x32_ps(f, is), s8, 0x20);
    const __m256 cv = _mm256_sub_ps(
        sq, _mm256_div_ps(_mm256_mul_ps(_mm256_permutevar8x32_ps(f, ia), _mm256_permutevar8x32_ps(f, ib)), fc));
    float* cov = ws.cov[i].data();
    _mm_storeu_ps(cov, _mm256_castps256_ps128(cv));
    _mm_storel_pi(reinterpret_cast<__m64*>(cov + 4), _mm256_extractf128_ps(cv, 1));
    _mm256_storeu_ps(out + 8 * k, cv);
    pix[k++] = static_cast<std::int32_t>(i);
  }
  return k;
}

/// Lanes where y <= mid, the smaller root of q(t) = t^2 - s t + pr with s = c2 - x and
/// pr = c1 - x s (the other two eigenvalues when x is the smallest): y <= s / 2 and q(y) >= 0.
__attribute__((target("avx2"))) inline __m256d belowMid(__m256d c1, __m256d c2, __m256d x, __m256d y) {
  const __m256d s = _mm256_sub_pd(c2, x);
  const __m256d pr = _mm256_sub_pd(c1, _mm256_mul_pd(x, s));
  const __m256d q = _mm256_add_pd(_mm256_mul_pd(_mm256_sub_pd(y, s), y), pr);
  return _mm256_and_pd(_mm256_cmp_pd(_mm256_add_pd(y, y), s, _CMP_LE_OQ), _mm256_cmp_pd(q, _mm256_setzero_pd(), _CMP_GE_OQ));
}


/// Loads entries k .. k + 3 of cv8 ({a00 a01 a02 a11 a12 a22 - -} floats, transposed, widened),
/// scales, forms the cubic and the start point (solveBatchAvx2's operations per lane).
__attribute__((target("avx2"), always_inline)) inline void solveStart(SolveLanes& L, const float* e) {
  const __m128 fzero = _mm_setzero_ps();
  __m128 l0 = _mm_loadu_ps(e), l1 = _mm_loadu_ps(e + 8), l2 = _mm_loadu_ps(e + 16), l3 = _mm_loadu_ps(e + 24);
  _MM_TRANSPOSE4_PS(l0, l1, l2, l3);
  const __m128 h01 = _mm_unpacklo_ps(_mm_loadl_pi(fzero, reinterpret_cast<const __m64*>(e + 4)),
                                     _mm_loadl_pi(fzero, reinterpret_cast<const __m64*>(e + 12)));
  const __m128 h23 = _mm_unpacklo_ps(_mm_loadl_pi(fzero, reinterpret_cast<const __m64*>(e + 20)),
                                     _mm_loadl_pi(fzero, reinterpret_cast<const __m64*>(e + 28)));
  __m256d a00 = _mm256_cvtps_pd(l0), a01 = _mm256_cvtps_pd(l1), a02 = _mm256_cvtps_pd(l2), a11 = _mm256_cvtps_pd(l3),
          a12 = _mm256_cvtps_pd(_mm_movelh_ps(h01, h23)), a22 = _mm256_cvtps_pd(_mm_movehl_ps(h23, h01));
  cubicStart(L, a00, a01, a02, a11, a12, a22);
}

/// One Halley step; from the second on (check) the acceptance and gap tests. Returns the lanes
/// finished (accepted or rejected) as a 4-bit mask.
__attribute__((target("avx2"), always_inline)) inline int solveStep(SolveLanes& L, bool check) {
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0), two = _mm256_set1_pd(2.0),
                three = _mm256_set1_pd(3.0), six = _mm256_set1_pd(6.0);
  const __m256d absmask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
  const __m256d x = L.x, c0 = L.c0, c1 = L.c1, c2 = L.c2;
  const __m256d p = _mm256_sub_pd(_mm256_mul_pd(_mm256_add_pd(_mm256_mul_pd(_mm256_sub_pd(x, c2), x), c1), x), c0);
  const __m256d dp = _mm256_add_pd(_mm256_mul_pd(_mm256_sub_pd(_mm256_mul_pd(three, x), _mm256_mul_pd(two, c2)), x), c1);
  const __m256d ddp = _mm256_sub_pd(_mm256_mul_pd(six, x), _mm256_mul_pd(two, c2));
  const __m256d den = _mm256_sub_pd(_mm256_mul_pd(two, _mm256_mul_pd(dp, dp)), _mm256_mul_pd(p, ddp));
  const __m256d live = _mm256_and_pd(_mm256_cmp_pd(dp, zero, _CMP_GT_OQ), _mm256_cmp_pd(den, zero, _CMP_GT_OQ));
  L.good = _mm256_and_pd(L.good, live);
  __m256d step = _mm256_div_pd(_mm256_mul_pd(_mm256_mul_pd(_mm256_set1_pd(-2.0), p), dp), _mm256_blendv_pd(one, den, live));
  step = _mm256_and_pd(step, live);
  L.x = _mm256_add_pd(x, step);
  if (!check) return 0;
  // Accept once |step| <= 2e-3 gap, i.e. y = x + 500 |step| <= mid (belowMid, no square root),
  // or |step| <= kStepDone.
  const __m256d astep = _mm256_and_pd(step, absmask);
  L.accepted = _mm256_or_pd(belowMid(c1, c2, L.x, _mm256_add_pd(L.x, _mm256_mul_pd(_mm256_set1_pd(500.0), astep))),
                            _mm256_cmp_pd(astep, _mm256_set1_pd(kStepDone), _CMP_LE_OQ));
  // Left of the smallest root mid(x) - x overestimates the gap (the other roots of
  // p(t) = p(x) lie between the two larger eigenvalues): below kMinEigenGap now, the window
  // goes to pcl::eigen33 anyway, and iterating on would not change that.
  L.good = _mm256_and_pd(L.good, belowMid(c1, c2, L.x, _mm256_add_pd(L.x, _mm256_set1_pd(kMinEigenGap))));
  return _mm256_movemask_pd(_mm256_or_pd(L.accepted, _mm256_xor_pd(L.good, _mm256_castsi256_pd(_mm256_set1_epi64x(-1)))));
}

/// The eigenvector of the four lanes (solveBatchAvx2's last steps), then setNormal's flip and
/// offset in four float lanes, stored for the pixels pix[0..3]; lanes not converged are queued
/// (entry k0 + lane) for the scalar solver, rejected ones and close flips get pcl::eigen33.
__attribute__((target("avx2"), always_inline)) inline void solveFinish(SolveLanes& L, const OrganizedCloud& cloud, Workspace& ws,
                                                                       const std::int32_t* pix, std::size_t k0) {
  const __m256d absmask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
  const __m128 fzero = _mm_setzero_ps();
  const __m128 fabsmask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
  const __m128 fsign = _mm_castsi128_ps(_mm_set1_epi32(static_cast<int>(0x80000000u)));
  // Lanes not accepted in the fixed steps go to the scalar solver, which iterates on; lanes
  // rejected (no real step, gap, PCL's zero band) to pcl::eigen33 directly, as the scalar
  // solver would send them.
  const int unconverged = _mm256_movemask_pd(_mm256_andnot_pd(L.accepted, L.good));
  __m256d good = _mm256_and_pd(L.good, L.accepted);
  __m256d x = L.x;
  const __m256d a00 = L.a00, a01 = L.a01, a02 = L.a02, a11 = L.a11, a12 = L.a12, a22 = L.a22;
  // The gap to the middle eigenvalue at least kMinEigenGap: x + kMinEigenGap <= mid.
  good = _mm256_and_pd(good, belowMid(L.c1, L.c2, x, _mm256_add_pd(x, _mm256_set1_pd(kMinEigenGap))));
  const __m256d band = _mm256_set1_pd(kPclZeroBand);
  good = _mm256_and_pd(good, _mm256_cmp_pd(_mm256_and_pd(x, absmask), band, _CMP_GE_OQ));
  good = _mm256_and_pd(good, _mm256_cmp_pd(_mm256_and_pd(L.c0, absmask), band, _CMP_GE_OQ));
  __m256d v0, v1, v2;
  cofactorEigenvector(a00, a01, a02, a11, a12, a22, x, good, v0, v1, v2);
  __m128 n0 = _mm256_cvtpd_ps(v0), n1 = _mm256_cvtpd_ps(v1), n2 = _mm256_cvtpd_ps(v2);
  // setNormal in four lanes: the points, cos_theta = (0 - p) . n, |p|_1, flip, d = p . n.
  const CloudPoint* pts = cloud.points.data();
  const std::size_t ix[4] = {static_cast<std::size_t>(pix[0]), static_cast<std::size_t>(pix[1]),
                             static_cast<std::size_t>(pix[2]), static_cast<std::size_t>(pix[3])};
  __m128 px = _mm_loadu_ps(&pts[ix[0]].x), py = _mm_loadu_ps(&pts[ix[1]].x), pz = _mm_loadu_ps(&pts[ix[2]].x),
         pw = _mm_loadu_ps(&pts[ix[3]].x);
  _MM_TRANSPOSE4_PS(px, py, pz, pw);
  const __m128 cos_theta = _mm_add_ps(_mm_add_ps(_mm_mul_ps(_mm_sub_ps(fzero, px), n0), _mm_mul_ps(_mm_sub_ps(fzero, py), n1)),
                                      _mm_mul_ps(_mm_sub_ps(fzero, pz), n2));
  const __m128 pl1 = _mm_add_ps(_mm_add_ps(_mm_and_ps(px, fabsmask), _mm_and_ps(py, fabsmask)), _mm_and_ps(pz, fabsmask));
  const __m128 close = _mm_cmplt_ps(_mm_and_ps(cos_theta, fabsmask), _mm_mul_ps(_mm_set1_ps(kFlipMargin), pl1));
  const __m128 neg = _mm_and_ps(_mm_cmplt_ps(cos_theta, fzero), fsign);
  n0 = _mm_xor_ps(n0, neg), n1 = _mm_xor_ps(n1, neg), n2 = _mm_xor_ps(n2, neg);
  const __m128 d = _mm_add_ps(_mm_mul_ps(px, n0), _mm_add_ps(_mm_mul_ps(py, n1), _mm_mul_ps(pz, n2)));
  const __m128 tz = _mm_mul_ps(_mm_set1_ps(ws.dist_t), _mm_mul_ps(pz, pz));
  const int solved = _mm256_movemask_pd(good), near = _mm_movemask_ps(close);
  alignas(16) float on0[4], on1[4], on2[4], od[4], ol1[4], otz[4];
  _mm_store_ps(on0, n0), _mm_store_ps(on1, n1), _mm_store_ps(on2, n2), _mm_store_ps(od, d), _mm_store_ps(ol1, pl1),
      _mm_store_ps(otz, tz);
  for (int j = 0; j < 4; ++j) {
    const std::size_t i = ix[j];
    if ((unconverged >> j) & 1) {
      ws.retry.push_back(static_cast<std::int32_t>(k0) + j);
    } else if (!((solved >> j) & 1) || ((near >> j) & 1)) {
      setExactNormal(cloud, ws, i);
    } else {
      ws.nx[i] = on0[j];
      ws.ny[i] = on1[j];
      ws.nz[i] = on2[j];
      ws.d[i] = od[j];
      ws.l1[i] = ol1[j];
      ws.tz[i] = otz[j];
      ws.exact[i] = 0;
    }
  }
}

/// solveBatchAvx2's solver on the m entries of ws.cv8 (the same operations per lane; eight
/// windows in two independent groups, so that one group's divisions overlap the other's), then
/// the flip towards the sensor and the plane offset of setNormal, stored per pixel. Lanes the
/// vector solver does not finish go to the scalar solver, rejected ones and flips too close to
/// call to pcl::eigen33, as on the scalar path.
__attribute__((target("avx2"))) void solveRowAvx2(const OrganizedCloud& cloud, Workspace& ws, std::size_t m) {
  const float* cvs = ws.cv8.data();
  const std::int32_t* pix = ws.batch_pixel.data();
  ws.retry.clear();
  std::size_t k = 0;
  SolveLanes A, B;
  for (; k + 8 <= m; k += 8) {
    solveStart(A, cvs + 8 * k);
    solveStart(B, cvs + 8 * k + 32);
    for (int it = 0; it < kVectorIterations; ++it) {
      const int da = solveStep(A, it > 0), db = solveStep(B, it > 0);
      if ((da & db) == 0xF) break;
    }
    solveFinish(A, cloud, ws, pix + k, k);
    solveFinish(B, cloud, ws, pix + k + 4, k + 4);
  }
  for (; k + 4 <= m; k += 4) {
    solveStart(A, cvs + 8 * k);
    for (int it = 0; it < kVectorIterations; ++it)
      if (solveStep(A, it > 0) == 0xF) break;
    solveFinish(A, cloud, ws, pix + k, k);
  }
  for (; k < m; ++k) ws.retry.push_back(static_cast<std::int32_t>(k));
  for (const std::int32_t q : ws.retry) {
    const float* a = cvs + 8 * static_cast<std::size_t>(q);
    const double in[6] = {a[0], a[1], a[2], a[3], a[4], a[5]};
    float out[3];
    const std::size_t i = static_cast<std::size_t>(pix[q]);
    if (smallestEigenvectorScalar(in, out)) setNormal(cloud, ws, i, out[0], out[1], out[2]);
    else setExactNormal(cloud, ws, i);
  }
}

/// checkRow's margin tests on row o .. o + W - 1 in eight float lanes: bit c of left / up (one
/// byte per 8 pixels) set where the pair (c, c - 1) / (c, c - W) lies within the margins.
__attribute__((target("avx2"))) void marginRowAvx2(const Workspace& ws, std::size_t o, int W, bool up, float cos_angle,
                                                   std::uint8_t* left, std::uint8_t* upper) {
  const float* d = ws.d.data() + o;
  const float* x0 = ws.nx.data() + o;
  const float* y0 = ws.ny.data() + o;
  const float* z0 = ws.nz.data() + o;
  const float* l0 = ws.l1.data() + o;
  const float* t0 = ws.tz.data() + o;
  const __m256 absmask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
  const __m256 om = _mm256_set1_ps(kOffsetMargin), dm = _mm256_set1_ps(kDotMargin), ca = _mm256_set1_ps(cos_angle);
// (A lambda in a target("avx2") function is not compiled for AVX2: a macro instead.)
#define RANGENAV_NEAR8(c, off)                                                                                           \
  static_cast<std::uint8_t>(_mm256_movemask_ps(_mm256_or_ps(                                                           \
      _mm256_cmp_ps(_mm256_and_ps(_mm256_sub_ps(_mm256_and_ps(_mm256_sub_ps(_mm256_loadu_ps(d + (c)),                   \
                                                                            _mm256_loadu_ps(d + (c) + (off))),          \
                                                              absmask),                                                 \
                                                _mm256_loadu_ps(t0 + (c))),                                             \
                                  absmask),                                                                             \
                    _mm256_mul_ps(om, _mm256_add_ps(_mm256_loadu_ps(l0 + (c)), _mm256_loadu_ps(l0 + (c) + (off)))),     \
                    _CMP_LT_OQ),                                                                                        \
      _mm256_cmp_ps(                                                                                                    \
          _mm256_and_ps(                                                                                                \
              _mm256_sub_ps(                                                                                            \
                  _mm256_add_ps(_mm256_mul_ps(_mm256_loadu_ps(x0 + (c)), _mm256_loadu_ps(x0 + (c) + (off))),            \
                                _mm256_add_ps(_mm256_mul_ps(_mm256_loadu_ps(y0 + (c)), _mm256_loadu_ps(y0 + (c) + (off))), \
                                              _mm256_mul_ps(_mm256_loadu_ps(z0 + (c)), _mm256_loadu_ps(z0 + (c) + (off))))), \
                  ca),                                                                                                  \
              absmask),                                                                                                 \
          dm, _CMP_LT_OQ))))
  auto nearScalar = [&](int c, std::ptrdiff_t off) {
    const std::ptrdiff_t j = c + off;
    const bool a = std::fabs(std::fabs(d[c] - d[j]) - t0[c]) < kOffsetMargin * (l0[c] + l0[j]);
    const bool b = std::fabs(dot3(x0[c], y0[c], z0[c], x0[j], y0[j], z0[j]) - cos_angle) < kDotMargin;
    return a || b;
  };
  const int blocks = (W + 7) / 8;
  std::fill(left, left + blocks, std::uint8_t{0});
  std::fill(upper, upper + blocks, std::uint8_t{0});
  int c = 1;
  // Left pairs: pixels 1 .. W - 1, eight at a time from pixel 1 (bit c % 8 of byte c / 8).
  for (; c + 8 <= W; c += 8) {
    const unsigned bits = RANGENAV_NEAR8(c, -1);
    left[c / 8] |= static_cast<std::uint8_t>(bits << (c % 8));
    if (c % 8 && c / 8 + 1 < blocks) left[c / 8 + 1] |= static_cast<std::uint8_t>(bits >> (8 - c % 8));
  }
  for (; c < W; ++c)
    if (nearScalar(c, -1)) left[c / 8] |= static_cast<std::uint8_t>(1u << (c % 8));
  if (!up) return;
  c = 0;
  for (; c + 8 <= W; c += 8) upper[c / 8] = RANGENAV_NEAR8(c, -static_cast<std::ptrdiff_t>(W));
  for (; c < W; ++c)
    if (nearScalar(c, -static_cast<std::ptrdiff_t>(W))) upper[c / 8] |= static_cast<std::uint8_t>(1u << (c % 8));
#undef RANGENAV_NEAR8
}

/// Step 4's neighbour tests over the whole image in eight float lanes: ws.join[i] bit 0 where
/// pixel i joins its left neighbour, bit 1 its upper one (the same float operations as joins()).
__attribute__((target("avx2"))) void joinMapAvx2(Workspace& ws, int W, int H, float cos_angle) {
  const std::size_t n = static_cast<std::size_t>(W) * H;
  ws.join.resize(n);
  const float* d = ws.d.data();
  const float* x0 = ws.nx.data();
  const float* y0 = ws.ny.data();
  const float* z0 = ws.nz.data();
  const float* t0 = ws.tz.data();
  std::uint8_t* out = ws.join.data();
  const __m256 absmask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
  const __m256 ca = _mm256_set1_ps(cos_angle);
#define RANGENAV_JOINS8(i, off)                                                                                              \
  _mm256_and_ps(                                                                                                           \
      _mm256_cmp_ps(_mm256_and_ps(_mm256_sub_ps(_mm256_loadu_ps(d + (i)), _mm256_loadu_ps(d + (i) + (off))), absmask),      \
                    _mm256_loadu_ps(t0 + (i)), _CMP_LT_OQ),                                                                \
      _mm256_cmp_ps(                                                                                                       \
          _mm256_add_ps(_mm256_mul_ps(_mm256_loadu_ps(x0 + (i)), _mm256_loadu_ps(x0 + (i) + (off))),                       \
                        _mm256_add_ps(_mm256_mul_ps(_mm256_loadu_ps(y0 + (i)), _mm256_loadu_ps(y0 + (i) + (off))),         \
                                      _mm256_mul_ps(_mm256_loadu_ps(z0 + (i)), _mm256_loadu_ps(z0 + (i) + (off))))),       \
          ca, _CMP_GT_OQ))
  auto joinsScalar = [&](std::size_t i, std::ptrdiff_t off) {
    const std::size_t j = static_cast<std::size_t>(static_cast<std::ptrdiff_t>(i) + off);
    return std::fabs(d[i] - d[j]) < t0[i] && dot3(x0[i], y0[i], z0[i], x0[j], y0[j], z0[j]) > cos_angle;
  };
  const __m256i bit0 = _mm256_set1_epi32(1), bit1 = _mm256_set1_epi32(2);
  const __m256i pack = _mm256_setr_epi8(0, 4, 8, 12, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, 0, 4, 8, 12, -1, -1, -1, -1,
                                        -1, -1, -1, -1, -1, -1, -1, -1);
  for (int r = 0; r < H; ++r) {
    const std::size_t o = static_cast<std::size_t>(r) * W;
    const std::ptrdiff_t upoff = -static_cast<std::ptrdiff_t>(W);
    out[o] = r > 0 && joinsScalar(o, upoff) ? 2 : 0;
    int c = 1;
    for (; c + 8 <= W; c += 8) {
      const std::size_t i = o + static_cast<std::size_t>(c);
      __m256i code = _mm256_and_si256(_mm256_castps_si256(RANGENAV_JOINS8(i, -1)), bit0);
      if (r > 0) code = _mm256_or_si256(code, _mm256_and_si256(_mm256_castps_si256(RANGENAV_JOINS8(i, upoff)), bit1));
      const __m256i b = _mm256_shuffle_epi8(code, pack);  // bytes 0-3 and 16-19
      const std::uint32_t lo = static_cast<std::uint32_t>(_mm256_extract_epi32(b, 0)),
                          hi = static_cast<std::uint32_t>(_mm256_extract_epi32(b, 4));
      const std::uint64_t v = lo | (static_cast<std::uint64_t>(hi) << 32);
      std::memcpy(out + i, &v, 8);
    }
    for (; c < W; ++c) {
      const std::size_t i = o + static_cast<std::size_t>(c);
      out[i] = static_cast<std::uint8_t>((joinsScalar(i, -1) ? 1 : 0) | (r > 0 && joinsScalar(i, upoff) ? 2 : 0));
    }
  }
#undef RANGENAV_JOINS8
}
#endif

#if RANGENAV_PLANES_X86
/// 0xFF in byte j where bit j of the index is set.
struct ByteExpand {
  std::uint64_t v[256];
  ByteExpand() {
    for (unsigned b = 0; b < 256; ++b) {
      v[b] = 0;
      for (unsigned j = 0; j < 8; ++j)
        if ((b >> j) & 1) v[b] |= std::uint64_t{0xFF} << (8 * j);
    }
  }
};
const ByteExpand kByteExpand;

/// Step 1's depth-change map (edge 0, else 255) and the distance map's start (0 on edges, W + H
/// elsewhere), eight pixels at a time with the scalar loop's float operations.
__attribute__((target("avx2"))) void edgeMapAvx2(const CloudPoint* pts, int W, int H, float max_change, std::uint8_t* edge,
                                                 float* dist) {
  const std::size_t n = static_cast<std::size_t>(W) * H;
  std::memset(edge, 255, n);
  const __m256i zidx = _mm256_setr_epi32(2, 6, 10, 14, 18, 22, 26, 30);  // z of 8 consecutive points
  const __m256 absmask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
  const __m256 inf = _mm256_set1_ps(std::numeric_limits<float>::infinity());
  const __m256 one = _mm256_set1_ps(1.0f), two = _mm256_set1_ps(2.0f), mc = _mm256_set1_ps(max_change);
  auto clear = [&](std::size_t at, unsigned bits) {
    std::uint64_t e;
    std::memcpy(&e, edge + at, 8);
    e &= ~kByteExpand.v[bits];
    std::memcpy(edge + at, &e, 8);
  };
  for (int r = 0; r + 1 < H; ++r) {
    const float* z0 = &pts[static_cast<std::size_t>(r) * W].x;
    int c = 0;
    for (; c + 9 <= W; c += 8) {
      const std::size_t i = static_cast<std::size_t>(r) * W + c;
      const __m256 depth = _mm256_i32gather_ps(z0 + 4 * c, zidx, 4);
      const __m256 right = _mm256_i32gather_ps(z0 + 4 * (c + 1), zidx, 4);
      const __m256 down = _mm256_i32gather_ps(z0 + 4 * (c + W), zidx, 4);
      const __m256 change = _mm256_mul_ps(_mm256_mul_ps(mc, _mm256_add_ps(_mm256_and_ps(depth, absmask), one)), two);
      const __m256 fd = _mm256_cmp_ps(_mm256_and_ps(depth, absmask), inf, _CMP_LT_OQ);
      const __m256 fr = _mm256_cmp_ps(_mm256_and_ps(right, absmask), inf, _CMP_LT_OQ);
      const __m256 fw = _mm256_cmp_ps(_mm256_and_ps(down, absmask), inf, _CMP_LT_OQ);
      // Bad pairs: step above change or a non-finite end.
      const unsigned br = static_cast<unsigned>(_mm256_movemask_ps(_mm256_or_ps(
          _mm256_cmp_ps(_mm256_and_ps(_mm256_sub_ps(depth, right), absmask), change, _CMP_GT_OQ),
          _mm256_xor_ps(_mm256_and_ps(fd, fr), _mm256_castsi256_ps(_mm256_set1_epi32(-1))))));
      const unsigned bd = static_cast<unsigned>(_mm256_movemask_ps(_mm256_or_ps(
          _mm256_cmp_ps(_mm256_and_ps(_mm256_sub_ps(depth, down), absmask), change, _CMP_GT_OQ),
          _mm256_xor_ps(_mm256_and_ps(fd, fw), _mm256_castsi256_ps(_mm256_set1_epi32(-1))))));
      if (br | bd) {
        clear(i, br | bd);
        if (br) clear(i + 1, br);
        if (bd) clear(i + static_cast<std::size_t>(W), bd);
      }
    }
    for (; c + 1 < W; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * W + c;
      const float depth = pts[i].z, right = pts[i + 1].z, down = pts[i + W].z;
      const float change = max_change * (std::fabs(depth) + 1.0f) * 2.0f;
      if (std::fabs(depth - right) > change || !std::isfinite(depth) || !std::isfinite(right)) edge[i] = edge[i + 1] = 0;
      if (std::fabs(depth - down) > change || !std::isfinite(depth) || !std::isfinite(down)) edge[i] = edge[i + W] = 0;
    }
  }
  const __m256 far = _mm256_set1_ps(static_cast<float>(W + H));
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const __m128i e = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(edge + i));
    const __m256 is_edge = _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_cvtepu8_epi32(e), _mm256_setzero_si256()));
    _mm256_storeu_ps(dist + i, _mm256_andnot_ps(is_edge, far));
  }
  for (; i < n; ++i) dist[i] = edge[i] == 0 ? 0.0f : static_cast<float>(W + H);
}
#endif

/// Steps 1-3: normals and plane offsets of every pixel (NaN where PCL gives none).
void computeNormals(const OrganizedCloud& cloud, const OrganizedPlaneOptions& o, FilterKernel kernel, Workspace& ws) {
  const int W = cloud.cols, H = cloud.rows;
  const std::size_t n = cloud.points.size();
  const CloudPoint* pts = cloud.points.data();
  ws.nx.assign(n, kNaN);
  ws.ny.assign(n, kNaN);
  ws.nz.assign(n, kNaN);
  ws.d.assign(n, kNaN);
  ws.l1.resize(n);
  ws.tz.resize(n);
  ws.dist_t = static_cast<float>(o.distance_threshold_m);
#if RANGENAV_PLANES_X86
  const bool avx2 = kernel == FilterKernel::Avx2;
#else
  const bool avx2 = false;
#endif

  // 1. Depth-change map: a pixel next to a depth step (or an invalid pixel) is an edge (0).
  const float max_change = static_cast<float>(o.max_depth_change_m);
  std::vector<std::uint8_t>& edge = ws.depth_change;
  std::vector<float>& dist = ws.distance;
  dist.resize(n);
#if RANGENAV_PLANES_X86
  if (avx2) {
    edge.resize(n);
    edgeMapAvx2(pts, W, H, max_change, edge.data(), dist.data());
  } else
#endif
  {
  edge.assign(n, 255);
  for (int r = 0; r + 1 < H; ++r)
    for (int c = 0; c + 1 < W; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * W + c;
      const float depth = pts[i].z, right = pts[i + 1].z, down = pts[i + W].z;
      const float change = max_change * (std::fabs(depth) + 1.0f) * 2.0f;
      if (std::fabs(depth - right) > change || !std::isfinite(depth) || !std::isfinite(right)) edge[i] = edge[i + 1] = 0;
      if (std::fabs(depth - down) > change || !std::isfinite(depth) || !std::isfinite(down)) edge[i] = edge[i + W] = 0;
    }
  // Chamfer distance to the nearest edge pixel (1 and 1.4 steps), two sweeps over the flat array
  // (at the row ends the sweeps read the neighbouring row's first or last element, as PCL's do).
  for (std::size_t i = 0; i < n; ++i) dist[i] = edge[i] == 0 ? 0.0f : static_cast<float>(W + H);
  }
  for (int r = 1; r < H; ++r) {
    const float* prev = dist.data() + static_cast<std::size_t>(r - 1) * W;
    float* cur = dist.data() + static_cast<std::size_t>(r) * W;
    for (int c = 1; c < W; ++c) {
      const float v = std::min(std::min(prev[c - 1] + 1.4f, prev[c] + 1.0f), std::min(cur[c - 1] + 1.0f, prev[c + 1] + 1.4f));
      if (v < cur[c]) cur[c] = v;
    }
  }
  for (int r = H - 2; r >= 0; --r) {
    float* cur = dist.data() + static_cast<std::size_t>(r) * W;
    const float* next = cur + W;
    for (int c = W - 2; c >= 0; --c) {
      const float v = std::min(std::min(next[c - 1] + 1.4f, next[c] + 1.0f), std::min(cur[c + 1] + 1.0f, next[c + 1] + 1.4f));
      if (v < cur[c]) cur[c] = v;
    }
  }

  // 2. Integral images, rows computed as the windows reach them. Integral row k sums pixel rows
  // < k; a window of size s at row r spans integral rows r - s/2 .. r - s/2 + s.
  const float smoothing = static_cast<float>(o.normal_smoothing_px);
  if (!(smoothing < static_cast<float>(std::min(W, H)))) return;  // no pixel has a full window
  const int border = static_cast<int>(smoothing);
  if (H <= 2 * border || W <= 2 * border) return;  // (PCL: none either)
  const int max_rect = border;
  const int ring_rows = max_rect + 2;
  const std::size_t stride = static_cast<std::size_t>(W) + 1;
  ws.ring.resize(static_cast<std::size_t>(ring_rows) * stride);
  auto row = [&](int k) { return ws.ring.data() + static_cast<std::size_t>(k % ring_rows) * stride; };
  int computed = 0;  // integral rows 0 .. computed - 1 are in the ring
  auto computeRow = [&](int k) {
    IntegralEntry* cur = row(k);
#if RANGENAV_PLANES_X86
    if (avx2 && k > 0) {
      integralRowAvx2(cur, row(k - 1), pts + static_cast<std::size_t>(k - 1) * W, W);
      return;
    }
#endif
    std::fill(cur, cur + stride, IntegralEntry{});
    if (k == 0) return;
    const IntegralEntry* prev = row(k - 1);
    const CloudPoint* data = pts + static_cast<std::size_t>(k - 1) * W;
    for (int c = 0; c < W; ++c) {
      IntegralEntry& e = cur[c + 1];
      for (int j = 0; j < 10; ++j) e.s[j] = prev[c + 1].s[j] + cur[c].s[j] - prev[c].s[j];
      const float x = data[c].x, y = data[c].y, z = data[c].z;
      if (std::isfinite(x + (y + z))) {  // Eigen's sum() of three
        e.s[0] += static_cast<double>(x);
        e.s[1] += static_cast<double>(y);
        e.s[2] += static_cast<double>(z);
        e.s[3] += static_cast<double>(x * x);
        e.s[4] += static_cast<double>(x * y);
        e.s[5] += static_cast<double>(x * z);
        e.s[6] += static_cast<double>(y * y);
        e.s[7] += static_cast<double>(y * z);
        e.s[8] += static_cast<double>(z * z);
        e.s[9] += 1.0;
      }
    }
  };

  // Pairs whose region test (step 4) lies within the rounding margins get pcl::eigen33 normals on
  // both pixels, and the pairs of every pixel so changed are looked at again, until none is left:
  // then every test decides as it does on PCL's normals. Run after each row, on the pairs that
  // row completes (pairs with a row not yet done have a NaN offset and wait for it).
  const float cos_angle = std::cos(static_cast<float>(deg2rad(o.angular_threshold_deg)));
  const float dist_t = static_cast<float>(o.distance_threshold_m);
  auto borderline = [&](std::size_t i, std::size_t j) {
    // NaN offsets (no normal) fail every test below, as they fail PCL's.
    const float* d = ws.d.data();
    const float z = pts[i].z;
    const float t = dist_t * (z * z);
    const bool near = std::fabs(std::fabs(d[i] - d[j]) - t) < kOffsetMargin * (ws.l1[i] + ws.l1[j]) ||
                      std::fabs(dot3(ws.nx[i], ws.ny[i], ws.nz[i], ws.nx[j], ws.ny[j], ws.nz[j]) - cos_angle) < kDotMargin;
    return near && !(ws.exact[i] && ws.exact[j]);
  };
  ws.recheck.clear();
  auto check = [&](std::size_t i, std::size_t j) {  // the test PCL makes for pixel i and its earlier neighbour j
    if (!std::isfinite(pts[i].x) || !borderline(i, j)) return;
    for (std::size_t q : {i, j})
      if (!ws.exact[q]) {
        setExactNormal(cloud, ws, q);
        ws.recheck.push_back(q);
      }
  };
  ws.near_left.resize(static_cast<std::size_t>(W));
  ws.near_up.resize(static_cast<std::size_t>(W));
  auto checkRow = [&](int r) {
    // Branch-free margin tests over the row first (the compiler vectorises them), then the few
    // pairs flagged go through check().
    const std::size_t o = static_cast<std::size_t>(r) * W;
    const float* d = ws.d.data() + o;
    const float* x0 = ws.nx.data() + o;
    const float* y0 = ws.ny.data() + o;
    const float* z0 = ws.nz.data() + o;
    const float* l0 = ws.l1.data() + o;
    std::uint8_t* nl = ws.near_left.data();
    std::uint8_t* nu = ws.near_up.data();
#if RANGENAV_PLANES_X86
    if (avx2) {
      // Bit masks, eight pixels a byte; the flagged pairs in the scalar loop's order.
      marginRowAvx2(ws, o, W, r > 0, cos_angle, nl, nu);
      for (int b = 0; b < (W + 7) / 8; ++b) {
        unsigned m = static_cast<unsigned>(nl[b] | nu[b]);
        while (m) {
          const int j = __builtin_ctz(m);
          m &= m - 1;
          const std::size_t i = o + static_cast<std::size_t>(b * 8 + j);
          if ((nl[b] >> j) & 1) check(i, i - 1);
          if ((nu[b] >> j) & 1) check(i, i - W);
        }
      }
    } else
#endif
    {
    auto nearPair = [&](std::size_t c, std::ptrdiff_t off) {
      const std::ptrdiff_t j = static_cast<std::ptrdiff_t>(c) + off;
      const float z = pts[o + c].z;
      const float t = dist_t * (z * z);
      const bool a = std::fabs(std::fabs(d[c] - d[j]) - t) < kOffsetMargin * (l0[c] + l0[j]);
      const bool b = std::fabs(dot3(x0[c], y0[c], z0[c], x0[j], y0[j], z0[j]) - cos_angle) < kDotMargin;
      return static_cast<std::uint8_t>(a | b);
    };
    nl[0] = 0;
    for (std::size_t c = 1; c < static_cast<std::size_t>(W); ++c) nl[c] = nearPair(c, -1);
    if (r > 0)
      for (std::size_t c = 0; c < static_cast<std::size_t>(W); ++c) nu[c] = nearPair(c, -static_cast<std::ptrdiff_t>(W));
    for (int c = 0; c < W; ++c) {
      const std::size_t i = o + static_cast<std::size_t>(c);
      if (nl[c]) check(i, i - 1);
      if (r > 0 && nu[c]) check(i, i - W);
    }
    }
    while (!ws.recheck.empty()) {
      const std::size_t q = ws.recheck.back();
      ws.recheck.pop_back();
      const int qr = static_cast<int>(q / static_cast<std::size_t>(W)), qc = static_cast<int>(q % static_cast<std::size_t>(W));
      if (qc > 0) check(q, q - 1);
      if (qr > 0) check(q, q - W);
      if (qc + 1 < W) check(q + 1, q);
      if (qr + 1 < H) check(q + W, q);
    }
  };

  // 3. Per pixel: window covariance (PCL's float steps), smallest eigenvector, flip, offset.
  ws.cov.resize(n);
  ws.exact.assign(n, 0);
  ws.batch_pixel.resize(static_cast<std::size_t>(W));
  CovBatch& batch = ws.batch;
  const std::size_t max_half = static_cast<std::size_t>(max_rect) / 2;
  std::vector<const IntegralEntry*> rows(static_cast<std::size_t>(max_rect) + 2);
  for (int r = border; r < H - border; ++r) {
    while (computed <= std::min(H, r + (max_rect + 1) / 2 + 1)) computeRow(computed++);
    // rows[j] = integral row r - max_half + j
    for (std::size_t j = 0; j < rows.size(); ++j) rows[j] = row(r - static_cast<int>(max_half) + static_cast<int>(j));
#if RANGENAV_PLANES_X86
    if (avx2) {
      ws.cv8.resize(8 * static_cast<std::size_t>(W));
      const std::size_t m = windowRowAvx2(rows.data(), max_half, pts, dist.data(), smoothing, r, border, W, ws);
      solveRowAvx2(cloud, ws, m);
      checkRow(r);
      continue;
    }
#endif
    batch.reset(static_cast<std::size_t>(W));
    for (int c = border; c < W - border; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * W + c;
      WindowCorners w;
      if (!pixelWindow(rows.data(), max_half, pts, dist.data(), smoothing, i, c, w)) continue;
      const double count = w.b1[9] + w.t0[9] - w.t1[9] - w.b0[9];
      if (count == 0) continue;
      float sum[9];
      for (int j = 0; j < 9; ++j) sum[j] = static_cast<float>(w.b1[j] + w.t0[j] - w.t1[j] - w.b0[j]);
      const float fc = static_cast<float>(count);
      const float cv[6] = {sum[3] - (sum[0] * sum[0]) / fc, sum[4] - (sum[0] * sum[1]) / fc, sum[5] - (sum[0] * sum[2]) / fc,
                           sum[6] - (sum[1] * sum[1]) / fc, sum[7] - (sum[1] * sum[2]) / fc, sum[8] - (sum[2] * sum[2]) / fc};
      const std::size_t k = batch.size++;
      for (int j = 0; j < 6; ++j) {
        ws.cov[i][static_cast<std::size_t>(j)] = cv[j];
        batch.a[j][k] = static_cast<double>(cv[j]);
      }
      ws.batch_pixel[k] = static_cast<std::int32_t>(i);
    }
#if RANGENAV_PLANES_X86
    if (kernel == FilterKernel::Avx2) solveBatchAvx2(batch);
    else solveBatchScalar(batch, 0);
#else
    solveBatchScalar(batch, 0);
#endif
    for (std::size_t k = 0; k < batch.size; ++k) {
      const std::size_t i = static_cast<std::size_t>(ws.batch_pixel[k]);
      if (batch.ok[k]) setNormal(cloud, ws, i, batch.n[0][k], batch.n[1][k], batch.n[2][k]);
      else setExactNormal(cloud, ws, i);
    }
    checkRow(r);
  }
}

/// Step 5 for one region (pixel indices ascending): PCL's flatness test, i.e.
/// pcl::computeMeanAndCovarianceMatrix (float sums shifted by the first point, operation for
/// operation) and pcl::eigen33, curvature |lambda_min / trace| below kMaxRegionCurvature; then
/// the total-least-squares plane (as core/Geometry's fitPlaneLeastSquares: smallest eigenvector of
/// the scatter, here from double sums shifted by the first point, one pass) and its residuals.
/// False if the region is not flat or its points are collinear.
#if RANGENAV_PLANES_X86
/// fitRegion's sums in AVX2 lanes across the sums (each sum the same operations in the same
/// order as the scalar loop): accu = PCL's float sums {xx xy xz yy yz zz x y z} of the points
/// shifted by the first, q = the double sums {x y z xx xy xz yy yz zz}.
__attribute__((target("avx2"))) void regionSumsAvx2(const CloudPoint* pts, const std::int32_t* idx, std::size_t m, float accu[9],
                                                    double q[9]) {
  const CloudPoint& k0 = pts[static_cast<std::size_t>(idx[0])];
  const __m128 K = _mm_setr_ps(k0.x, k0.y, k0.z, 0.0f);
  const __m256d DK = _mm256_cvtps_pd(K);
  const __m128 ones = _mm_set1_ps(1.0f);
  const __m256i ia = _mm256_setr_epi32(0, 0, 0, 1, 1, 2, 0, 1);
  const __m256i ib = _mm256_setr_epi32(0, 1, 2, 1, 2, 2, 3, 3);  // lane 3 holds 1
  __m256 acc = _mm256_setzero_ps();
  float acc8 = 0.0f;
  const float kz = k0.z;
  __m256d s0 = _mm256_setzero_pd(), s1 = _mm256_setzero_pd(), s2 = _mm256_setzero_pd();
  for (std::size_t k = 0; k < m; ++k) {
    const CloudPoint& p = pts[static_cast<std::size_t>(idx[k])];
    const __m128 P = _mm_loadu_ps(&p.x);
    const __m128 D = _mm_blend_ps(_mm_sub_ps(P, K), ones, 0x8);  // x y z 1
    const __m256 Db = _mm256_insertf128_ps(_mm256_castps128_ps256(D), D, 1);
    acc = _mm256_add_ps(acc, _mm256_mul_ps(_mm256_permutevar8x32_ps(Db, ia), _mm256_permutevar8x32_ps(Db, ib)));
    acc8 += p.z - kz;
    const __m256d Q = _mm256_sub_pd(_mm256_cvtps_pd(P), DK);  // qx qy qz (intensity)
    s0 = _mm256_add_pd(s0, Q);
    s1 = _mm256_add_pd(s1, _mm256_mul_pd(_mm256_permute4x64_pd(Q, _MM_SHUFFLE(1, 0, 0, 0)),
                                         _mm256_permute4x64_pd(Q, _MM_SHUFFLE(1, 2, 1, 0))));
    s2 = _mm256_add_pd(s2, _mm256_mul_pd(_mm256_permute4x64_pd(Q, _MM_SHUFFLE(0, 0, 2, 1)),
                                         _mm256_permute4x64_pd(Q, _MM_SHUFFLE(0, 0, 2, 2))));
  }
  _mm256_storeu_ps(accu, acc);
  accu[8] = acc8;
  alignas(32) double t0[4], t1[4], t2[4];
  _mm256_store_pd(t0, s0), _mm256_store_pd(t1, s1), _mm256_store_pd(t2, s2);
  q[0] = t0[0], q[1] = t0[1], q[2] = t0[2];
  q[3] = t1[0], q[4] = t1[1], q[5] = t1[2], q[6] = t1[3];
  q[7] = t2[0], q[8] = t2[1];
}
#endif

bool fitRegion(const CloudPoint* pts, const std::int32_t* idx, std::size_t m, bool avx2, ExtractedPlane& out) {
  const CloudPoint& k0 = pts[static_cast<std::size_t>(idx[0])];
  const float kx = k0.x, ky = k0.y, kz = k0.z;
  float accu[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  double sx = 0, sy = 0, sz = 0, sxx = 0, sxy = 0, sxz = 0, syy = 0, syz = 0, szz = 0;
  const double dkx = kx, dky = ky, dkz = kz;
#if RANGENAV_PLANES_X86
  if (avx2) {
    double q[9];
    regionSumsAvx2(pts, idx, m, accu, q);
    sx = q[0], sy = q[1], sz = q[2], sxx = q[3], sxy = q[4], sxz = q[5], syy = q[6], syz = q[7], szz = q[8];
  }
#endif
  for (std::size_t k = 0; k < m && !avx2; ++k) {
    const CloudPoint& p = pts[static_cast<std::size_t>(idx[k])];
    const float x = p.x - kx, y = p.y - ky, z = p.z - kz;
    accu[0] += x * x;
    accu[1] += x * y;
    accu[2] += x * z;
    accu[3] += y * y;
    accu[4] += y * z;
    accu[5] += z * z;
    accu[6] += x;
    accu[7] += y;
    accu[8] += z;
    const double qx = static_cast<double>(p.x) - dkx, qy = static_cast<double>(p.y) - dky, qz = static_cast<double>(p.z) - dkz;
    sx += qx, sy += qy, sz += qz;
    sxx += qx * qx, sxy += qx * qy, sxz += qx * qz, syy += qy * qy, syz += qy * qz, szz += qz * qz;
  }
  const float fm = static_cast<float>(m);
  for (float& a : accu) a /= fm;
  Eigen::Matrix3f cov;
  cov(0, 0) = accu[0] - accu[6] * accu[6];
  cov(0, 1) = cov(1, 0) = accu[1] - accu[6] * accu[7];
  cov(0, 2) = cov(2, 0) = accu[2] - accu[6] * accu[8];
  cov(1, 1) = accu[3] - accu[7] * accu[7];
  cov(1, 2) = cov(2, 1) = accu[4] - accu[7] * accu[8];
  cov(2, 2) = accu[5] - accu[8] * accu[8];
  float value = 0.0f;
  Eigen::Vector3f vec;
  pcl::eigen33(cov, value, vec);
  const float trace = cov.coeff(0) + cov.coeff(4) + cov.coeff(8);
  const float curvature = trace != 0 ? std::abs(value / trace) : 0.0f;
  if (!(curvature < kMaxRegionCurvature)) return false;

  const double n = static_cast<double>(m);
  Eigen::Matrix3d scatter;
  scatter << sxx - sx * sx / n, sxy - sx * sy / n, sxz - sx * sz / n, 0, syy - sy * sy / n, syz - sy * sz / n, 0, 0,
      szz - sz * sz / n;
  scatter(1, 0) = scatter(0, 1);
  scatter(2, 0) = scatter(0, 2);
  scatter(2, 1) = scatter(1, 2);
  const Eigen::Vector3d mean(dkx + sx / n, dky + sy / n, dkz + sz / n);
  Plane pl;
  if (!planeFromScatter(scatter, mean, pl)) return false;  // collinear
  double ss = 0.0, worst = 0.0;
  for (std::size_t k = 0; k < m; ++k) {
    const CloudPoint& p = pts[static_cast<std::size_t>(idx[k])];
    const double r = pl.distance(Eigen::Vector3d(p.x, p.y, p.z));
    ss += r * r;
    worst = std::max(worst, std::fabs(r));
  }
  out.plane = pl;
  out.indices.assign(idx, idx + m);
  out.stats.points = m;
  out.stats.rms_m = std::sqrt(ss / n);
  out.stats.max_m = worst;
  return true;
}

}  // namespace

void validateOrganizedPlaneOptions(const OrganizedPlaneOptions& o) {
  if (!(o.distance_threshold_m > 0)) throw ConfigError("organized planes: distance_threshold_m must be > 0");
  if (!(o.angular_threshold_deg > 0 && o.angular_threshold_deg < 90))
    throw ConfigError("organized planes: angular_threshold_deg must be in (0, 90)");
  if (!(o.max_depth_change_m > 0)) throw ConfigError("organized planes: max_depth_change_m must be > 0");
  if (!(o.normal_smoothing_px >= 1)) throw ConfigError("organized planes: normal_smoothing_px must be >= 1");
  if (o.min_points < 3) throw ConfigError("organized planes: min_points must be >= 3");
  if (o.max_planes < 1) throw ConfigError("organized planes: max_planes must be >= 1");
}

namespace {

/// Validates, and returns the kernel extractPlanesOrganized runs: Avx2 or Scalar.
FilterKernel organizedKernel(const OrganizedCloud& cloud, const OrganizedPlaneOptions& o) {
  validateOrganizedPlaneOptions(o);
  if (!isOrganized(cloud))
    throw InputError("organized planes: the cloud is not organized (" + std::to_string(cloud.rows) + " x " +
                     std::to_string(cloud.cols) + ")");
  const FilterKernel kernel = o.kernel == FilterKernel::Avx2 || (o.kernel == FilterKernel::Auto &&
                                                                   resolveFilterKernel(FilterKernel::Auto) == FilterKernel::Avx2)
                                  ? resolveFilterKernel(FilterKernel::Avx2)
                                  : FilterKernel::Scalar;
  if (o.kernel == FilterKernel::Sse2) resolveFilterKernel(FilterKernel::Sse2);  // throws where unsupported
  return kernel;
}

}  // namespace

detail::OrganizedPlanesTrace detail::traceOrganizedPlanes(const OrganizedCloud& cloud, const OrganizedPlaneOptions& o) {
  const FilterKernel kernel = organizedKernel(cloud, o);
  Workspace& ws = workspace();
  computeNormals(cloud, o, kernel, ws);
  const std::size_t n = cloud.points.size();
  const int W = cloud.cols, H = cloud.rows;
  OrganizedPlanesTrace t;
  t.kernel = kernel;
  t.distance = ws.distance;
  t.nx = ws.nx, t.ny = ws.ny, t.nz = ws.nz, t.d = ws.d;
  t.exact = ws.exact;
  t.exact.resize(n, 0);
  t.cov.assign(n, {kNaN, kNaN, kNaN, kNaN, kNaN, kNaN});
  for (std::size_t i = 0; i < n && i < ws.cov.size(); ++i)
    if (std::isfinite(ws.d[i])) t.cov[i] = ws.cov[i];
  const float cos_angle = std::cos(static_cast<float>(deg2rad(o.angular_threshold_deg)));
#if RANGENAV_PLANES_X86
  if (kernel == FilterKernel::Avx2) {
    joinMapAvx2(ws, W, H, cos_angle);
    t.join = ws.join;
    return t;
  }
#endif
  // The scalar path's tests (extractPlanesOrganized's joins()), as a map.
  t.join.assign(n, 0);
  const float dist_t = static_cast<float>(o.distance_threshold_m);
  auto joins = [&](std::size_t i, std::size_t j) {
    const float z = cloud.points[i].z;
    return std::fabs(ws.d[i] - ws.d[j]) < dist_t * (z * z) &&
           dot3(ws.nx[i], ws.ny[i], ws.nz[i], ws.nx[j], ws.ny[j], ws.nz[j]) > cos_angle;
  };
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * W + c;
      t.join[i] = static_cast<std::uint8_t>((c > 0 && joins(i, i - 1) ? 1 : 0) | (r > 0 && joins(i, i - W) ? 2 : 0));
    }
  return t;
}

std::vector<ExtractedPlane> extractPlanesOrganized(const OrganizedCloud& cloud, const OrganizedPlaneOptions& o) {
  const FilterKernel kernel = organizedKernel(cloud, o);
  Workspace& ws = workspace();
  computeNormals(cloud, o, kernel, ws);

  // 4. Regions: pixel i joins its left and upper neighbour j when |d_i - d_j| < t z_i^2 and
  // n_i . n_j > cos(angle) (pcl::PlaneCoefficientComparator, depth dependent, z of pixel i).
  const int W = cloud.cols, H = cloud.rows;
  const std::size_t n = cloud.points.size();
  const CloudPoint* pts = cloud.points.data();
  const float cos_angle = std::cos(static_cast<float>(deg2rad(o.angular_threshold_deg)));
  const float dist_t = static_cast<float>(o.distance_threshold_m);
  const float* nx = ws.nx.data();
  const float* ny = ws.ny.data();
  const float* nz = ws.nz.data();
  const float* d = ws.d.data();
  auto joins = [&](std::size_t i, std::size_t j) {
    const float z = pts[i].z;
    const float t = dist_t * (z * z);
    return std::fabs(d[i] - d[j]) < t && dot3(nx[i], ny[i], nz[i], nx[j], ny[j], nz[j]) > cos_angle;
  };
  ws.label.assign(n, -1);
  ws.parent.clear();
  std::int32_t* label = ws.label.data();
#if RANGENAV_PLANES_X86
  const bool avx2 = kernel == FilterKernel::Avx2;
  if (avx2) joinMapAvx2(ws, W, H, cos_angle);
#else
  const bool avx2 = false;
#endif
  const std::uint8_t* join = ws.join.data();
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * W + c;
      if (!std::isfinite(pts[i].x)) continue;
      std::int32_t l = -1;
      if (c > 0 && (avx2 ? (join[i] & 1) != 0 : joins(i, i - 1))) l = label[i - 1];
      if (r > 0 && (avx2 ? (join[i] & 2) != 0 : joins(i, i - W))) {
        const std::int32_t u = label[i - W];
        if (l < 0) {
          l = u;
        } else if (u >= 0) {
          const std::int32_t a = findRoot(ws.parent, l), b = findRoot(ws.parent, u);
          if (a < b) ws.parent[static_cast<std::size_t>(b)] = a;
          else ws.parent[static_cast<std::size_t>(a)] = b;
        }
      }
      if (l < 0) {
        l = static_cast<std::int32_t>(ws.parent.size());
        ws.parent.push_back(l);
      }
      label[i] = l;
    }
  // Region sizes, then the members of the large ones in pixel order (counting sort by root).
  // Every label's parent is a smaller label (or itself): one ascending pass leaves roots.
  const std::size_t nl = ws.parent.size();
  std::int32_t* parent = ws.parent.data();
  for (std::size_t l = 0; l < nl; ++l) parent[l] = parent[parent[l]];
  ws.root_size.assign(nl, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (label[i] >= 0) {
      label[i] = parent[label[i]];
      ++ws.root_size[static_cast<std::size_t>(label[i])];
    }
  ws.root_start.assign(nl + 1, 0);
  for (std::size_t l = 0; l < nl; ++l)
    ws.root_start[l + 1] = ws.root_start[l] + (static_cast<std::size_t>(ws.root_size[l]) > o.min_points ? ws.root_size[l] : 0);
  ws.members.resize(static_cast<std::size_t>(ws.root_start[nl]));
  std::vector<std::int32_t> fill(ws.root_start.begin(), ws.root_start.end() - 1);
  for (std::size_t i = 0; i < n; ++i)
    if (label[i] >= 0 && static_cast<std::size_t>(ws.root_size[static_cast<std::size_t>(label[i])]) > o.min_points)
      ws.members[static_cast<std::size_t>(fill[static_cast<std::size_t>(label[i])]++)] = static_cast<std::int32_t>(i);

  // 5. Flat regions (PCL's curvature test on the region covariance), refit by least squares.
  std::vector<ExtractedPlane> planes;
  for (std::size_t l = 0; l < nl; ++l) {
    const std::int32_t b = ws.root_start[l], e = ws.root_start[l + 1];
    if (b == e) continue;
    ExtractedPlane p;
    if (fitRegion(pts, ws.members.data() + b, static_cast<std::size_t>(e - b), avx2, p)) planes.push_back(std::move(p));
  }
  std::stable_sort(planes.begin(), planes.end(), [](const ExtractedPlane& a, const ExtractedPlane& b) {
    return a.indices.size() != b.indices.size() ? a.indices.size() > b.indices.size() : a.indices.front() < b.indices.front();
  });
  if (static_cast<int>(planes.size()) > o.max_planes) planes.resize(static_cast<std::size_t>(o.max_planes));
  return planes;
}

}  // namespace rangenav
