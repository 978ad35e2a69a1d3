/// \file PgmIO.cpp
/// Binary PGM (netpbm P5) range images, 8-bit or 16-bit big-endian samples.
#include <algorithm>
#include <cctype>
#include <string>
#include <sys/stat.h>

#include "core/Paths.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Limits.hpp"
#include "io/Detail.hpp"
#include "io/RangeIO.hpp"

namespace rangenav {
namespace {

using io_detail::num;
using io_detail::pixelName;

constexpr long long kMaxSide = 1 << 20;  ///< [pixels] largest width or height we accept
constexpr double kMaxMaxval = 65535;

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }

/// Reads the next header number at `pos`, skipping whitespace and '#' comments.
long long nextNumber(const std::string& bytes, std::size_t& pos, const char* what, const std::string& path) {
  while (pos < bytes.size()) {
    if (isSpace(bytes[pos])) {
      ++pos;
    } else if (bytes[pos] == '#') {
      while (pos < bytes.size() && bytes[pos] != '\n') ++pos;
    } else {
      break;
    }
  }
  const std::size_t start = pos;
  long long v = 0;
  while (pos < bytes.size() && std::isdigit(static_cast<unsigned char>(bytes[pos])) && pos - start < 12)
    v = v * 10 + (bytes[pos++] - '0');
  if (pos == start || pos - start >= 12 || (pos < bytes.size() && !isSpace(bytes[pos])))
    throw FormatError(path + ": PGM header: expected " + what + " (a decimal number) at byte offset " +
                      std::to_string(start));
  return v;
}

}  // namespace

RangeImage readPgm(const std::string& path, const RangeReadOptions& options) {
  const std::string bytes = readFile(path);
  if (bytes.empty()) throw FormatError(path + ": empty file, expected a PGM header ('P5')");
  if (bytes.size() < 2 || bytes[0] != 'P' || bytes[1] != '5')
    throw FormatError(path + ": not a binary PGM (expected magic 'P5')");
  std::size_t pos = 2;
  if (pos >= bytes.size() || !isSpace(bytes[pos]))
    throw FormatError(path + ": PGM header: expected whitespace after 'P5'");
  const long long width = nextNumber(bytes, pos, "the width", path);
  const long long height = nextNumber(bytes, pos, "the height", path);
  const long long maxval = nextNumber(bytes, pos, "maxval", path);
  if (width < 1 || height < 1 || width > kMaxSide || height > kMaxSide)
    throw FormatError(path + ": PGM size " + std::to_string(width) + "x" + std::to_string(height) +
                      " is out of range (expected 1.." + std::to_string(kMaxSide) + " each)");
  if (maxval < 1 || maxval > 65535)
    throw FormatError(path + ": PGM maxval " + std::to_string(maxval) + " is out of range (expected 1..65535)");
  if (pos >= bytes.size())
    throw FormatError(path + ": truncated PGM: no whitespace and no data after maxval");
  ++pos;  // exactly one whitespace character ends the header

  // Check the data size before allocating anything the header claims.
  const std::size_t bytes_per_sample = maxval < 256 ? 1 : 2;
  checkImagePixels(height, width, path + ": PGM height x width");
  const std::size_t expected = static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * bytes_per_sample;
  const std::size_t found = bytes.size() - pos;
  if (found < expected)
    throw FormatError(path + ": truncated PGM data: expected " + std::to_string(expected) + " bytes (" +
                      std::to_string(width) + "x" + std::to_string(height) + " x " +
                      std::to_string(bytes_per_sample) + ") after byte offset " + std::to_string(pos) + ", found " +
                      std::to_string(found));
  if (found > expected)
    throw FormatError(path + ": " + std::to_string(found - expected) + " bytes of trailing garbage after the PGM data (byte offset " +
                      std::to_string(pos + expected) + ")");

  RangeImage image(static_cast<int>(height), static_cast<int>(width));
  image.range_type = bytes_per_sample == 1 ? SampleType::U8 : SampleType::U16;
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data() + pos);
  for (std::size_t i = 0; i < image.size(); ++i) {
    const unsigned v = bytes_per_sample == 1 ? p[i] : (unsigned{p[2 * i]} << 8) | unsigned{p[2 * i + 1]};
    if (v > maxval)
      throw FormatError(path + ": pixel " + pixelName(i, image.cols) + " has value " + std::to_string(v) +
                        " above maxval " + std::to_string(maxval) + " (byte offset " +
                        std::to_string(pos + i * bytes_per_sample) + ")");
    image.range[i] = v;
    image.valid[i] = (options.invalid_value && image.range[i] == *options.invalid_value) ? 0 : 1;
  }
  if (options.intensity_beside_pgm) {
    const std::string side = intensityPgmBeside(path);
    struct stat st {};
    if (side != path && ::stat(side.c_str(), &st) == 0) {
      const RangeImage inten = readPgm(side, RangeReadOptions{std::nullopt});
      if (inten.rows != image.rows || inten.cols != image.cols)
        throw FormatError(side + ": intensity image is " + std::to_string(inten.rows) + "x" + std::to_string(inten.cols) +
                          " (rows x cols) but " + path + " is " + std::to_string(image.rows) + "x" +
                          std::to_string(image.cols));
      image.intensity = inten.range;
      image.intensity_type = inten.range_type;
    }
  }
  return image;
}

std::string intensityPgmBeside(const std::string& pgm_path) {
  return withoutExtension(pgm_path) + ".intensity.pgm";
}

void writePgm(const std::string& path, const RangeImage& image, const RangeWriteOptions& options) {
  image.checkConsistent(path);
  io_detail::checkInvalidValue(options.invalid_value, 0, kMaxMaxval, path);
  std::vector<unsigned> values(image.size());
  unsigned largest = 0;
  for (std::size_t i = 0; i < image.size(); ++i) {
    values[i] = static_cast<unsigned>(io_detail::integerSampleFor(image, i, options.invalid_value, 0, kMaxMaxval, path));
    largest = std::max(largest, values[i]);
  }
  // 8-bit samples when every value fits, else 16-bit: the choice depends on the values only,
  // so rewriting a file we read gives the same bytes.
  const unsigned maxval = largest <= 255 ? 255 : 65535;
  std::string bytes = "P5\n" + std::to_string(image.cols) + " " + std::to_string(image.rows) + "\n" +
                      std::to_string(maxval) + "\n";
  const std::size_t start = bytes.size();
  if (maxval == 255) {
    bytes.resize(start + image.size());
    for (std::size_t i = 0; i < image.size(); ++i) bytes[start + i] = static_cast<char>(values[i]);
  } else {
    bytes.resize(start + 2 * image.size());
    for (std::size_t i = 0; i < image.size(); ++i) {
      bytes[start + 2 * i] = static_cast<char>(values[i] >> 8);
      bytes[start + 2 * i + 1] = static_cast<char>(values[i] & 0xff);
    }
  }
  writeFileAtomically(path, bytes);
}

}  // namespace rangenav
