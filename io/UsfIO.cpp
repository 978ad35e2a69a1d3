/// \file UsfIO.cpp
/// USF SegComp Perceptron range images (docs/camera-model.md §5).
#include <cmath>
#include <cstdint>
#include <sstream>

#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Limits.hpp"
#include "io/Detail.hpp"
#include "io/RangeIO.hpp"

namespace rangenav {
namespace {

using io_detail::num;
using io_detail::pixelName;

constexpr int kHeaderLines = 10;        ///< text lines before the empty line
constexpr std::size_t kMaxHeaderLine = 1024;  ///< [bytes] longest header line we accept
constexpr long long kMaxSide = 65536;    ///< [pixels] largest rows or cols we accept
constexpr std::uint32_t kRangeMask = 4095;
constexpr int kRangeBits = 12;
constexpr double kMaxIntensity = (1u << 20) - 1;  ///< 32 - 12 bits

/// Parses "<key>: N" (line `line_no` of `path`).
int parseSizeLine(const std::string& line, const std::string& key, const std::string& path, int line_no) {
  const std::string where = path + ":" + std::to_string(line_no);
  const std::string prefix = key + ":";
  if (line.rfind(prefix, 0) != 0)
    throw FormatError(where + ": expected '" + prefix + " N' (USF header), found '" + line.substr(0, 40) + "'");
  std::istringstream ss(line.substr(prefix.size()));
  long long n = 0;
  std::string rest;
  if (!(ss >> n) || (ss >> rest))
    throw FormatError(where + ": expected '" + prefix + " N' with an integer N, found '" + line.substr(0, 40) + "'");
  if (n < 1 || n > kMaxSide)
    throw FormatError(where + ": " + key + " " + std::to_string(n) + " is out of range (expected 1.." +
                      std::to_string(kMaxSide) + ")");
  return static_cast<int>(n);
}

}  // namespace

RangeImage readUsf(const std::string& path, const RangeReadOptions& options) {
  // The header first (11 lines of at most kMaxHeaderLine bytes): rows x cols is checked against
  // the pixel limit and the file's size before the data is read or anything is allocated.
  const std::uint64_t file_size = fileSize(path);
  const std::string head = readFilePrefix(path, (kHeaderLines + 1) * (kMaxHeaderLine + 1));
  if (head.empty()) throw FormatError(path + ": empty file, expected a USF header ('rows: N')");
  // Header: 10 text lines and one empty line, each ended by '\n'.
  std::vector<std::string> lines;
  std::size_t pos = 0;
  for (int i = 0; i <= kHeaderLines; ++i) {
    const std::size_t eol = head.find('\n', pos);
    if (eol == std::string::npos || eol - pos > kMaxHeaderLine)
      throw FormatError(path + ":" + std::to_string(i + 1) + ": USF header line not ended by a newline (expected " +
                        std::to_string(kHeaderLines) + " header lines and an empty line)");
    std::string line = head.substr(pos, eol - pos);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
    pos = eol + 1;
  }
  const int rows = parseSizeLine(lines[0], "rows", path, 1);
  const int cols = parseSizeLine(lines[1], "cols", path, 2);
  if (!lines[kHeaderLines].empty())
    throw FormatError(path + ":" + std::to_string(kHeaderLines + 1) +
                      ": expected an empty line after the 10 USF header lines, found '" +
                      lines[kHeaderLines].substr(0, 40) + "'");

  // Check the size the header claims before reading or allocating it.
  checkImagePixels(rows, cols, path + ":1-2: USF rows x cols");
  const std::uint64_t expected = static_cast<std::uint64_t>(rows) * static_cast<std::uint64_t>(cols) * 4;
  const std::uint64_t found = file_size - pos;
  if (found < expected)
    throw FormatError(path + ": truncated USF data: expected " + std::to_string(expected) + " bytes (" +
                      std::to_string(rows) + "x" + std::to_string(cols) + " 32-bit words) after byte offset " +
                      std::to_string(pos) + ", found " + std::to_string(found));
  if (found > expected)
    throw FormatError(path + ": " + std::to_string(found - expected) + " bytes of trailing garbage after the " +
                      std::to_string(rows) + "x" + std::to_string(cols) + " words (byte offset " +
                      std::to_string(pos + expected) + ")");

  const std::string bytes = readFile(path);
  if (bytes.size() != file_size) throw FormatError(path + ": the file changed while it was being read");
  RangeImage image(rows, cols);
  image.range_type = SampleType::U16;
  image.intensity_type = SampleType::U32;
  image.intensity.assign(image.size(), 0.0);
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data() + pos);
  for (std::size_t i = 0; i < image.size(); ++i, p += 4) {
    const std::uint32_t word = (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) |
                               (std::uint32_t{p[2]} << 8) | std::uint32_t{p[3]};
    image.range[i] = static_cast<double>(word & kRangeMask);
    image.intensity[i] = static_cast<double>(word >> kRangeBits);
    image.valid[i] = (options.invalid_value && image.range[i] == *options.invalid_value) ? 0 : 1;
  }
  return image;
}

void writeUsf(const std::string& path, const RangeImage& image, const RangeWriteOptions& options) {
  image.checkConsistent(path);
  if (image.rows > kMaxSide || image.cols > kMaxSide)
    throw InputError(path + ": image " + std::to_string(image.rows) + "x" + std::to_string(image.cols) +
                     " is too large for USF (at most " + std::to_string(kMaxSide) + " per side)");
  io_detail::checkInvalidValue(options.invalid_value, 0, kRangeMask, path);

  std::ostringstream header;
  header << "rows: " << image.rows << "\n"
         << "cols: " << image.cols << "\n"
         << "rangenav USF range image\n"
         << "format: big-endian 32-bit words, row-major, row 0 at the top\n"
         << "range: word & 4095 [range units]\n"
         << "intensity: word >> 12\n"
         << "invalid_value: " << (options.invalid_value ? num(*options.invalid_value) : std::string("none")) << "\n"
         << "valid_pixels: " << image.validCount() << "\n"
         << "pixels: " << image.size() << "\n"
         << "writer: rangenav io\n"
         << "\n";
  std::string bytes = header.str();
  const std::size_t start = bytes.size();
  bytes.resize(start + image.size() * 4);
  auto* p = reinterpret_cast<unsigned char*>(&bytes[start]);
  for (std::size_t i = 0; i < image.size(); ++i, p += 4) {
    const double range = io_detail::integerSampleFor(image, i, options.invalid_value, 0, kRangeMask, path);
    double intensity = 0.0;
    if (image.hasIntensity()) {
      intensity = image.intensity[i];
      if (!(intensity >= 0 && intensity <= kMaxIntensity) || intensity != std::floor(intensity))
        throw FormatError(path + ": pixel " + pixelName(i, image.cols) + " has intensity " + num(intensity) +
                          ", expected an integer in [0, 2^20)");
    }
    const std::uint32_t word =
        (static_cast<std::uint32_t>(intensity) << kRangeBits) | static_cast<std::uint32_t>(range);
    p[0] = static_cast<unsigned char>(word >> 24);
    p[1] = static_cast<unsigned char>(word >> 16);
    p[2] = static_cast<unsigned char>(word >> 8);
    p[3] = static_cast<unsigned char>(word);
  }
  writeFileAtomically(path, bytes);
}

}  // namespace rangenav
