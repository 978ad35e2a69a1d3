#pragma once
/// \file Detail.hpp
/// Internal helpers of rangenav_io shared by its .cpp files; not part of the public API.
/// PCL-free: the PCD header is parsed and checked here before PCL ever sees the file, because
/// PCL allocates whatever the header claims and misreads truncated data.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/RangeImage.hpp"
#include "io/PcdEncoding.hpp"

namespace rangenav::io_detail {

/// One field of a PCD header, at its offset in the interleaved point record.
struct PcdField {
  std::string name;
  SampleType type = SampleType::F32;
  int count = 1;
  std::size_t offset = 0;  ///< [bytes] within one point
};

struct PcdHeader {
  std::vector<PcdField> fields;
  int width = 0;
  int height = 0;
  std::size_t points = 0;
  std::size_t point_step = 0;   ///< [bytes] sum of size * count over the fields
  PcdEncoding encoding = PcdEncoding::Ascii;
  std::size_t data_offset = 0;  ///< [bytes] first byte after the DATA line

  /// nullptr if there is no field of that name.
  const PcdField* find(const std::string& name) const;
  /// "x y z intensity" (for messages).
  std::string fieldList() const;
};

/// Parses the header of the PCD file whose whole content is `bytes` and checks that the body
/// matches it (data size, compressed sizes, ASCII line and token counts, integer tokens).
/// Throws FormatError naming `path` (and the line or byte offset).
PcdHeader parseAndCheckPcd(const std::string& bytes, const std::string& path);

/// Parses the header only: `bytes` may be just the first part of the file (64 KiB hold any
/// header we accept). Throws FormatError naming `path`.
PcdHeader parsePcdHeader(const std::string& bytes, const std::string& path);

/// Largest PCD header we accept [bytes]; a header probe reads this much (plus a margin).
constexpr std::size_t kMaxPcdHeaderBytes = 1 << 16;

/// The first `n` bytes of the file at `path` (fewer if it is shorter). InputError if it cannot be opened.
std::string readHead(const std::string& path, std::size_t n);

/// True if `head` (the first bytes of a file) starts like a PLY file ("ply" + newline).
bool looksLikePly(const std::string& head);
/// True if the first line of `head` that is not blank or a comment (`#`, `//`) holds three or
/// more numbers (an XYZ/ASC text cloud).
bool looksLikeXyz(const std::string& head);

/// True if `head` (the first bytes of a file) starts like a PCD file.
bool looksLikePcd(const std::string& head);

/// Reads a stored sample of type t (native byte order).
double loadSample(const std::uint8_t* p, SampleType t);
/// Stores v as type t (native byte order); v must be representable (see checkSample).
void storeSample(std::uint8_t* p, SampleType t, double v);
/// Empty if v can be stored exactly as type t (floats: finite values within range, or any
/// non-finite value), else the reason ("is not an integer", "is outside [0, 255]", ...).
std::string sampleProblem(double v, SampleType t);
/// Smallest and largest value of an integer type.
double sampleMin(SampleType t);
double sampleMax(SampleType t);
bool isFloat(SampleType t);

/// Throws InputError unless `invalid` is unset or an integer in [lo, hi].
void checkInvalidValue(const std::optional<double>& invalid, double lo, double hi, const std::string& path);
/// The raw integer to store for pixel i of an integer format holding [lo, hi]: `invalid` for an
/// invalid pixel, else the range, which must be an integer in [lo, hi] other than `invalid`.
/// Throws FormatError naming the pixel.
double integerSampleFor(const RangeImage& image, std::size_t i, const std::optional<double>& invalid, double lo,
                        double hi, const std::string& path);

/// Splits on spaces, tabs and carriage returns, as PCL's ASCII reader does.
std::vector<std::string> split(const std::string& line);

/// "(row 3, col 7)".
std::string pixelName(std::size_t index, int cols);
/// Lower-case copy.
std::string lower(std::string s);
/// Formats a double without trailing zeros ("4095", "0.5").
std::string num(double v);

}  // namespace rangenav::io_detail
