#pragma once
/// \file RangeFilters.hpp
/// Filters on raw range images (before conversion to a cloud): a k x k median that ignores invalid
/// pixels (pcl::MedianFilter's result, by SIMD kernels), and range gating with masks of why a pixel
/// was dropped (standoff / minimum range, maximum range, wrap-around suspect).
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/RangeImage.hpp"

namespace rangenav {

/// Instruction set of a filter kernel, chosen at run time (function target attributes, no
/// -march flag for the whole build). Auto = the widest the CPU supports.
enum class FilterKernel { Auto, Scalar, Sse2, Avx2 };
const char* toString(FilterKernel k);
/// True if `k` can run on this CPU and build (Auto and Scalar always).
bool filterKernelSupported(FilterKernel k);
/// The kernel `k` runs as on this CPU (Auto -> Avx2, Sse2 or Scalar). Throws InputError if a
/// fixed kernel is asked for and not supported.
FilterKernel resolveFilterKernel(FilterKernel k);

/// k x k median of the valid raw ranges around each valid pixel (pcl::MedianFilter semantics: the
/// window is clipped at the image border, invalid pixels are ignored, the median of n values is
/// the (n/2)-th smallest, 0-based, i.e. the upper median for even n; invalid pixels stay invalid
/// and keep their stored value). k odd, >= 1; ConfigError otherwise. Intensity is copied.
/// The ranges pass through float, as in pcl::MedianFilter (exact for the integer ranges of 24
/// bits or fewer).
///
/// Images whose valid ranges are all integers in [0, 65534] (every raw image) take an integer
/// kernel: per pixel a bitwise search for the smallest value v with more than n/2 window values
/// <= v, 16 (SSE2: 8) pixels per instruction. Other images take the scalar nth_element path.
/// Every kernel gives the same values.
RangeImage medianFilter(const RangeImage& image, int k, FilterKernel kernel = FilterKernel::Auto);
/// Same, into `out` (its buffers are reused).
void medianFilter(const RangeImage& image, int k, RangeImage& out, FilterKernel kernel = FilterKernel::Auto);

/// Why range gating dropped a pixel.
enum class GateReason : std::uint8_t { Kept = 0, Invalid = 1, BelowMin = 2, AboveMax = 3, WrapSuspect = 4 };

struct RangeGateOptions {
  double min_units = -std::numeric_limits<double>::infinity();  ///< [range units] drop r < min
  double max_units = std::numeric_limits<double>::infinity();   ///< [range units] drop r > max
  /// Wrap-around check: a valid pixel whose raw range differs from the k x k median of the valid
  /// pixels around it (medianFilter) by more than wrap_jump_units is a suspect (its phase wrapped
  /// past 2^bits - 1, so it reads far too near, or a neighbour did). 0 = no check; else odd >= 3.
  /// The AVX2 kernel decides it without the median value (two counts per pixel: is the median
  /// at most r - D or at least r + D); the others compare with medianFilter. Same mask.
  int wrap_window = 7;
  double wrap_jump_units = 2048.0;  ///< [range units], > 0; half the ambiguity interval for 12 bits
};

struct RangeGateResult {
  RangeImage image;                 ///< dropped pixels invalid (valid = 0), stored value kept
  std::vector<GateReason> mask;     ///< per pixel, row-major
  std::size_t below_min = 0;        ///< [pixels]
  std::size_t above_max = 0;        ///< [pixels]
  std::size_t wrap_suspects = 0;    ///< [pixels]
};

/// Gates in this order: r < min_units, r > max_units, then the wrap check on the pixels left
/// (the median is taken over the pixels that passed the first two gates; medianFilter with `kernel`).
RangeGateResult rangeGate(const RangeImage& image, const RangeGateOptions& options,
                          FilterKernel kernel = FilterKernel::Auto);

}  // namespace rangenav
