// filters.median's kernels against pcl::MedianFilter (the reference, run here on the same
// images): seeded range images with scattered and clustered holes, odd sizes (partial SIMD blocks,
// clipped windows at every border, even counts of valid values), 12-bit, full 16-bit and
// non-integer ranges, through every kernel the CPU supports.
#include <gtest/gtest.h>
#include <pcl/filters/median_filter.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "core/Error.hpp"
#include "filters/RangeFilters.hpp"

namespace rangenav {
namespace {

/// pcl::MedianFilter on the organized grid (col, row, range), NaN where invalid; the result
/// written back to the valid, finite pixels, as filters.median did before its own kernels.
RangeImage pclMedian(const RangeImage& image, int k) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr grid(
      new pcl::PointCloud<pcl::PointXYZ>(static_cast<std::uint32_t>(image.cols), static_cast<std::uint32_t>(image.rows)));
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
  EXPECT_EQ(out.size(), image.size());
  RangeImage result = image;
  for (int r = 0; r < image.rows; ++r)
    for (int c = 0; c < image.cols; ++c) {
      const std::size_t i = image.index(r, c);
      if (image.valid[i] && std::isfinite(image.range[i]))
        result.range[i] = static_cast<double>(out(static_cast<std::size_t>(c), static_cast<std::size_t>(r)).z);
    }
  return result;
}

/// A smooth surface with noise, a depth step, scattered holes (share `holes`) and a few
/// rectangular blocks of holes; invalid pixels hold `invalid_value`.
RangeImage seededImage(int rows, int cols, unsigned seed, double holes, int max_value, double invalid_value = 0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, 6);
  RangeImage img(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const std::size_t i = img.index(r, c);
      double v = 0.55 * max_value + 0.2 * max_value * std::sin(0.05 * r) * std::cos(0.03 * c) + noise(rng);
      if (c > cols / 2 && r < rows / 3) v -= 0.4 * max_value;  // a depth step
      if (u(rng) < 0.01) v = u(rng) * max_value;                // outliers
      img.range[i] = std::clamp(std::round(v), 1.0, static_cast<double>(max_value));
      img.valid[i] = u(rng) >= holes;
    }
  std::uniform_int_distribution<int> rr(0, rows - 1), cc(0, cols - 1), side(1, 9);
  for (int b = 0; b < 6; ++b) {
    const int r0 = rr(rng), c0 = cc(rng), h = side(rng), w = side(rng);
    for (int r = r0; r < std::min(rows, r0 + h); ++r)
      for (int c = c0; c < std::min(cols, c0 + w); ++c) img.valid[img.index(r, c)] = 0;
  }
  for (std::size_t i = 0; i < img.size(); ++i)
    if (!img.valid[i]) img.range[i] = invalid_value;
  return img;
}

std::vector<FilterKernel> kernels() {
  std::vector<FilterKernel> ks;
  for (FilterKernel k : {FilterKernel::Scalar, FilterKernel::Sse2, FilterKernel::Avx2, FilterKernel::Auto})
    if (filterKernelSupported(k)) ks.push_back(k);
  return ks;
}

void expectSameImage(const RangeImage& got, const RangeImage& want, const std::string& what) {
  ASSERT_EQ(got.rows, want.rows) << what;
  ASSERT_EQ(got.cols, want.cols) << what;
  ASSERT_EQ(got.valid, want.valid) << what;
  ASSERT_EQ(got.intensity, want.intensity) << what;
  for (std::size_t i = 0; i < want.size(); ++i) {
    const double g = got.range[i], w = want.range[i];
    if (std::isnan(w)) ASSERT_TRUE(std::isnan(g)) << what << " pixel " << i;
    else ASSERT_EQ(g, w) << what << " pixel (" << i / want.cols << ", " << i % want.cols << ")";
  }
}

TEST(MedianFilter, EveryKernelEqualsPclMedianFilterOnImagesWithHoles) {
  struct Case {
    int rows, cols, k;
    double holes;
    int max_value;
  };
  const Case cases[] = {{64, 64, 7, 0.05, 4095},  {37, 53, 7, 0.3, 4095},  {19, 101, 3, 0.2, 4095},
                        {41, 29, 5, 0.5, 4095},   {23, 40, 9, 0.1, 4095},  {2, 17, 7, 0.0, 4095},
                        {30, 35, 7, 0.15, 65534}, {50, 18, 11, 0.25, 255}, {8, 8, 15, 0.4, 4095}};
  unsigned seed = 11;
  for (const Case& cs : cases) {
    const RangeImage img = seededImage(cs.rows, cs.cols, seed++, cs.holes, cs.max_value, 7);
    const RangeImage want = pclMedian(img, cs.k);
    for (FilterKernel kern : kernels())
      expectSameImage(medianFilter(img, cs.k, kern), want,
                      std::to_string(cs.rows) + "x" + std::to_string(cs.cols) + " k=" + std::to_string(cs.k) + " " +
                          toString(kern));
  }
}

TEST(MedianFilter, EvenCountsTakeTheUpperMedianAsPclDoes) {
  // A 2 x 2 image with k = 3: every window is the whole image, four values 10 20 30 40; PCL's
  // nth_element at n/2 = 2 picks 30, the upper median.
  RangeImage img(2, 2);
  img.range = {10, 40, 20, 30};
  img.valid = {1, 1, 1, 1};
  const RangeImage want = pclMedian(img, 3);
  EXPECT_EQ(want.range[0], 30.0);
  for (FilterKernel kern : kernels()) expectSameImage(medianFilter(img, 3, kern), want, toString(kern));
  // A 1 x 4 valid strip inside a 2-row image: windows of 2 or 3 valid values.
  RangeImage strip(2, 4);
  strip.range = {5, 1, 9, 3, 0, 0, 0, 0};
  strip.valid = {1, 1, 1, 1, 0, 0, 0, 0};
  const RangeImage ws = pclMedian(strip, 3);
  EXPECT_EQ(ws.range[0], 5.0);  // {5, 1} -> sorted 1 5, index 1
  EXPECT_EQ(ws.range[3], 9.0);  // {9, 3} -> 3 9, index 1
  for (FilterKernel kern : kernels()) expectSameImage(medianFilter(strip, 3, kern), ws, toString(kern));
}

TEST(MedianFilter, NonIntegerAndLargeRangesTakeTheScalarPathAndStillEqualPcl) {
  RangeImage img = seededImage(33, 47, 5, 0.2, 4095);
  img.intensity.assign(img.size(), 3.0);
  for (std::size_t i = 0; i < img.size(); i += 7) img.range[i] += 0.37;  // not integers
  RangeImage big = seededImage(33, 47, 6, 0.2, 65534);
  big.range[100] = 65535;  // above the integer kernels' range
  big.valid[100] = 1;
  RangeImage nonfinite = seededImage(33, 47, 8, 0.2, 4095);
  nonfinite.range[200] = std::numeric_limits<double>::quiet_NaN();  // valid but NaN: ignored, kept
  nonfinite.valid[200] = 1;
  nonfinite.range[300] = std::numeric_limits<double>::infinity();
  nonfinite.valid[300] = 1;
  RangeImage negative = seededImage(20, 20, 9, 0.1, 4095);
  negative.range[42] = -17;
  for (const RangeImage* im : {&img, &big, &nonfinite, &negative}) {
    const RangeImage want = pclMedian(*im, 7);
    for (FilterKernel kern : kernels()) expectSameImage(medianFilter(*im, 7, kern), want, toString(kern));
  }
}

TEST(MedianFilter, InPlaceCallAndBadInput) {
  const RangeImage img = seededImage(21, 34, 3, 0.2, 4095);
  RangeImage same = img;
  medianFilter(same, 5, same);
  expectSameImage(same, pclMedian(img, 5), "in place");
  EXPECT_THROW(medianFilter(img, 0), ConfigError);
  EXPECT_THROW(medianFilter(img, 4), ConfigError);
  RangeImage row(1, 9);
  EXPECT_THROW(medianFilter(row, 3), InputError);
  EXPECT_NO_THROW(medianFilter(row, 1));
  EXPECT_TRUE(filterKernelSupported(FilterKernel::Scalar));
  EXPECT_NE(resolveFilterKernel(FilterKernel::Auto), FilterKernel::Auto);
}

/// The wrap mask from its definition: |r - median of the valid k x k window| > jump, with
/// pcl::MedianFilter's median.
std::vector<std::uint8_t> referenceSuspects(const RangeImage& gated, int k, double jump) {
  const RangeImage med = pclMedian(gated, k);
  std::vector<std::uint8_t> s(gated.size(), 0);
  for (std::size_t i = 0; i < gated.size(); ++i) s[i] = gated.valid[i] && std::fabs(gated.range[i] - med.range[i]) > jump;
  return s;
}

TEST(RangeGate, WrapCheckEqualsItsDefinitionOnEveryKernel) {
  RangeImage img = seededImage(48, 70, 4, 0.1, 4095);
  for (std::size_t i = 5; i < img.size(); i += 61)
    if (img.valid[i]) img.range[i] = std::fmod(img.range[i] + 2500, 4096);  // wrapped-looking pixels
  // Jumps at which many pixels sit exactly on the boundary (|r - median| == jump), windows with
  // and without a specialised kernel.
  for (const double jump : {2048.0, 40.0, 40.5, 1.0, 70000.0})
    for (const int k : {3, 7, 9}) {
      RangeGateOptions o;
      o.min_units = 50;
      o.max_units = 4000;
      o.wrap_window = k;
      o.wrap_jump_units = jump;
      RangeGateOptions gates_only = o;
      gates_only.wrap_window = 0;
      const RangeGateResult gated = rangeGate(img, gates_only);
      const std::vector<std::uint8_t> want = referenceSuspects(gated.image, k, jump);
      std::size_t n_want = 0;
      for (auto v : want) n_want += v;
      if (jump == 2048.0 && k == 7) {
        EXPECT_GE(n_want, 5u);
      }
      if (jump == 70000.0) {
        EXPECT_EQ(n_want, 0u);
      }
      for (FilterKernel kern : kernels()) {
        const RangeGateResult g = rangeGate(img, o, kern);
        const std::string what = std::string(toString(kern)) + " k=" + std::to_string(k) + " jump=" + std::to_string(jump);
        EXPECT_EQ(g.wrap_suspects, n_want) << what;
        EXPECT_EQ(g.below_min, gated.below_min) << what;
        EXPECT_EQ(g.above_max, gated.above_max) << what;
        for (std::size_t i = 0; i < img.size(); ++i) {
          ASSERT_EQ(g.mask[i] == GateReason::WrapSuspect, want[i] != 0) << what << " pixel " << i;
          ASSERT_EQ(g.image.valid[i], gated.image.valid[i] && !want[i]) << what << " pixel " << i;
        }
      }
    }
}

}  // namespace
}  // namespace rangenav
