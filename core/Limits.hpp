#pragma once
/// \file Limits.hpp
/// Limits on sizes that come from input, checked before anything is allocated or iterated, and
/// the normalization of angles read from input (docs/limits.md has every limit and where it is
/// checked). A size beyond its limit is an InputError naming the file and key it came from.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

namespace rangenav {

/// Most pixels an image read from input may have: 2^26 = 67 108 864, e.g. 8192 x 8192 (a
/// RangeImage takes 17 bytes per pixel, so about 1.1 GB at the limit).
constexpr long long kMaxImagePixels = 1LL << 26;

/// Throws FormatError "<what>: <rows> x <cols> = N pixels, more than the limit ..." when
/// rows * cols exceeds kMaxImagePixels (any rows, cols: no overflow). `what` names the file and
/// the keys the size comes from ("scan.range:1-2: USF rows x cols").
void checkImagePixels(long long rows, long long cols, const std::string& what);

/// Most cells a 2-D grid read from input may have: 2^26 = 67 108 864, e.g. 8192 x 8192.
constexpr long long kMaxGridCells = 1LL << 26;

/// Throws InputError "<what>: a grid of <w> x <h> cells, expected ..." unless 1 <= w, h and
/// w * h <= max_cells (any w, h, also NaN or huge: no overflow). `what` names the file and key.
void checkGridCells(double width, double height, const std::string& what, long long max_cells = kMaxGridCells);

/// A finite angle [rad] brought within one turn: itself when |a| <= 2 pi, else the equivalent
/// angle in [-pi, pi] (std::remainder, exact). Headings read from input go through it, so a yaw
/// of 1e17 deg is an ordinary heading and no loop has to unwind it.
double reduceAngle(double a);

/// Size [bytes] of a regular file; InputError if it is missing or not a regular file.
std::uint64_t fileSize(const std::string& path);

/// The first min(max_bytes, size) bytes of a regular file (errors as readFile): lets a reader
/// check a header's claims before it reads, or allocates, what the header promises.
std::string readFilePrefix(const std::string& path, std::size_t max_bytes);

}  // namespace rangenav
