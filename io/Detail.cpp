#include "io/Detail.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "core/Error.hpp"
#include "core/Limits.hpp"

namespace rangenav {

PcdEncoding pcdEncodingFromString(const std::string& name) {
  if (name == "ascii") return PcdEncoding::Ascii;
  if (name == "binary") return PcdEncoding::Binary;
  if (name == "binary_compressed") return PcdEncoding::BinaryCompressed;
  throw InputError("PCD encoding '" + name + "': expected ascii, binary or binary_compressed");
}

std::string toString(PcdEncoding e) {
  switch (e) {
    case PcdEncoding::Ascii: return "ascii";
    case PcdEncoding::Binary: return "binary";
    case PcdEncoding::BinaryCompressed: return "binary_compressed";
  }
  return "?";
}

namespace io_detail {
namespace {

/// Limits that reject absurd headers before anything is allocated.
constexpr long long kMaxSide = 1LL << 24;           ///< [points] per WIDTH or HEIGHT
constexpr std::size_t kMaxDataBytes = 1ULL << 32;  ///< [bytes] of uncompressed point data
/// LZF expands at most 264 bytes out of a 3-byte back reference; anything claiming a larger
/// ratio than this is corrupt.
constexpr std::size_t kMaxLzfRatio = 128;

long long parseInteger(const std::string& tok, const std::string& where) {
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(tok.c_str(), &end, 10);
  if (tok.empty() || *end != '\0' || errno == ERANGE)
    throw FormatError(where + ": expected an integer, found '" + tok + "'");
  return v;
}

std::uint32_t readLe32(const std::string& bytes, std::size_t at) {
  std::uint32_t v = 0;
  std::memcpy(&v, bytes.data() + at, 4);  // PCD binary data is little-endian (x86 native)
  return v;
}

/// Checks one ASCII token against the field type, as PCL will parse it.
void checkAsciiToken(const std::string& tok, SampleType t, const std::string& where) {
  if (isFloat(t)) {
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (*end != '\0') throw FormatError(where + ": expected a number, found '" + tok + "'");
    if (std::isfinite(v) && !sampleProblem(v, t).empty())
      throw FormatError(where + ": value '" + tok + "' does not fit type " + toString(t));
    return;
  }
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(tok.c_str(), &end, 10);
  if (tok.empty() || *end != '\0' || errno == ERANGE)
    throw FormatError(where + ": expected an integer for type " + toString(t) + ", found '" + tok + "'");
  const std::string problem = sampleProblem(static_cast<double>(v), t);
  if (!problem.empty()) throw FormatError(where + ": value " + tok + " " + problem);
}

void checkAsciiBody(const std::string& bytes, const PcdHeader& h, const std::string& path) {
  std::vector<SampleType> column_types;
  for (const auto& f : h.fields)
    for (int c = 0; c < f.count; ++c) column_types.push_back(f.type);
  std::size_t pos = h.data_offset;
  std::size_t line_no = 0;
  // Line numbers in messages count from the top of the file.
  const std::size_t header_lines = static_cast<std::size_t>(std::count(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(h.data_offset), '\n'));
  std::size_t point = 0;
  while (pos < bytes.size()) {
    std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) eol = bytes.size();
    const std::string line = bytes.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    const auto tokens = split(line);
    if (tokens.empty()) continue;
    const std::string where = path + ":" + std::to_string(header_lines + line_no);
    if (point >= h.points)
      throw FormatError(where + ": more data lines than the " + std::to_string(h.points) + " POINTS of the header");
    if (tokens.size() != column_types.size())
      throw FormatError(where + ": expected " + std::to_string(column_types.size()) + " values (" +
                        h.fieldList() + "), found " + std::to_string(tokens.size()));
    for (std::size_t k = 0; k < tokens.size(); ++k) checkAsciiToken(tokens[k], column_types[k], where);
    ++point;
  }
  if (point != h.points)
    throw FormatError(path + ": truncated ASCII data: expected " + std::to_string(h.points) +
                      " points, found " + std::to_string(point));
}

}  // namespace

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) out.emplace_back(line, start, i - start);
  }
  return out;
}

const PcdField* PcdHeader::find(const std::string& name) const {
  for (const auto& f : fields)
    if (f.name == name) return &f;
  return nullptr;
}

std::string PcdHeader::fieldList() const {
  std::string s;
  for (const auto& f : fields) s += (s.empty() ? "" : " ") + f.name;
  return s;
}

std::string readHead(const std::string& path, std::size_t n) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open for reading");
  std::string head(n, '\0');
  in.read(&head[0], static_cast<std::streamsize>(n));
  head.resize(static_cast<std::size_t>(in.gcount()));
  return head;
}

bool looksLikePly(const std::string& head) {
  return head.size() >= 4 && head.compare(0, 3, "ply") == 0 && (head[3] == '\n' || head[3] == '\r');
}

bool looksLikeXyz(const std::string& head) {
  std::size_t pos = 0;
  while (pos < head.size()) {
    std::size_t eol = head.find('\n', pos);
    if (eol == std::string::npos) eol = head.size();
    std::string line = head.substr(pos, eol - pos);
    pos = eol + 1;
    for (char& c : line)
      if (c == ',' || c == ';') c = ' ';
    const auto tok = split(line);
    if (tok.empty() || tok[0][0] == '#' || tok[0].rfind("//", 0) == 0) continue;
    if (tok.size() < 3) return false;
    for (const auto& t : tok) {
      char* end = nullptr;
      std::strtod(t.c_str(), &end);
      if (end == t.c_str() || *end != '\0') return false;
    }
    return true;
  }
  return false;
}

bool looksLikePcd(const std::string& head) {
  std::size_t pos = 0;
  while (pos < head.size()) {
    std::size_t eol = head.find('\n', pos);
    if (eol == std::string::npos) eol = head.size();
    const std::string line = head.substr(pos, eol - pos);
    pos = eol + 1;
    if (line.rfind("# .PCD", 0) == 0) return true;
    if (line.empty() || line[0] == '#') continue;
    return line.rfind("VERSION", 0) == 0 || line.rfind("FIELDS", 0) == 0;
  }
  return false;
}

PcdHeader parsePcdHeader(const std::string& bytes, const std::string& path) {
  if (bytes.empty()) throw FormatError(path + ": empty file, expected a PCD header");
  PcdHeader h;
  std::vector<std::string> names, sizes, types, counts;
  long long width = -1, height = -1, points = -1;
  bool have_data = false, have_count = false;
  std::map<std::string, int> seen;  // keyword -> the line it was on: each may be given once
  std::size_t pos = 0;
  int line_no = 0;
  while (pos < bytes.size() && !have_data) {
    if (pos > kMaxPcdHeaderBytes)
      throw FormatError(path + ": no DATA line within the first " + std::to_string(kMaxPcdHeaderBytes) + " bytes");
    const std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos)
      throw FormatError(path + ":" + std::to_string(line_no + 1) + ": header ends before its DATA line");
    const std::string line = bytes.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    const std::string where = path + ":" + std::to_string(line_no);
    const auto tok = split(line);
    if (tok.empty() || tok[0][0] == '#') continue;
    const std::string& key = tok[0];
    const std::vector<std::string> rest(tok.begin() + 1, tok.end());
    // A second FIELDS, SIZE, COUNT, POINTS... would redefine the layout: PCL sizes its buffer
    // from the first POINTS and its fields from the last lines, and copied past the end of the
    // file (found by fuzz_pcd).
    if (const auto [it, first] = seen.emplace(key, line_no); !first)
      throw FormatError(where + ": " + key + " given twice (first on line " + std::to_string(it->second) +
                        "); a PCD header has each keyword once");
    auto single = [&]() {
      if (rest.size() != 1) throw FormatError(where + ": " + key + " expects one value");
      return parseInteger(rest[0], where + ": " + key);
    };
    if (key == "VERSION") continue;
    if (key == "VIEWPOINT") {
      if (rest.size() != 7) throw FormatError(where + ": VIEWPOINT expects 7 numbers");
      continue;
    }
    if (key == "FIELDS") names = rest;
    else if (key == "SIZE") sizes = rest;
    else if (key == "TYPE") types = rest;
    else if (key == "COUNT") { counts = rest; have_count = true; }
    else if (key == "WIDTH") width = single();
    else if (key == "HEIGHT") height = single();
    else if (key == "POINTS") points = single();
    else if (key == "DATA") {
      if (rest.size() != 1) throw FormatError(where + ": DATA expects ascii, binary or binary_compressed");
      if (rest[0] == "ascii") h.encoding = PcdEncoding::Ascii;
      else if (rest[0] == "binary") h.encoding = PcdEncoding::Binary;
      else if (rest[0] == "binary_compressed") h.encoding = PcdEncoding::BinaryCompressed;
      else throw FormatError(where + ": unknown DATA encoding '" + rest[0] + "' (expected ascii, binary or binary_compressed)");
      have_data = true;
    } else {
      throw FormatError(where + ": unknown PCD header keyword '" + key + "'");
    }
  }
  if (!have_data) throw FormatError(path + ": PCD header has no DATA line");
  h.data_offset = pos;

  if (names.empty()) throw FormatError(path + ": PCD header has no FIELDS");
  if (sizes.size() != names.size() || types.size() != names.size() || (have_count && counts.size() != names.size()))
    throw FormatError(path + ": PCD header lists " + std::to_string(names.size()) + " FIELDS but " +
                      std::to_string(sizes.size()) + " SIZE, " + std::to_string(types.size()) + " TYPE" +
                      (have_count ? ", " + std::to_string(counts.size()) + " COUNT" : std::string()) + " entries");
  for (std::size_t i = 0; i < names.size(); ++i) {
    PcdField f;
    f.name = names[i];
    const std::string where = path + ": field '" + f.name + "'";
    const long long size = parseInteger(sizes[i], where + " SIZE");
    if (types[i].size() != 1) throw FormatError(where + ": TYPE must be one letter (U, I or F), found '" + types[i] + "'");
    f.type = sampleTypeFromPcd(types[i][0], static_cast<int>(std::clamp(size, -1LL, 1024LL)), where);
    const long long count = have_count ? parseInteger(counts[i], where + " COUNT") : 1;
    if (count < 1 || count > 1 << 20) throw FormatError(where + ": COUNT " + std::to_string(count) + " is out of range");
    f.count = static_cast<int>(count);
    f.offset = h.point_step;
    h.point_step += sampleSize(f.type) * static_cast<std::size_t>(f.count);
    if (h.find(f.name) && f.name != "_") throw FormatError(where + ": listed twice in FIELDS");
    h.fields.push_back(f);
  }
  if (width < 0) throw FormatError(path + ": PCD header has no WIDTH");
  if (height < 0) throw FormatError(path + ": PCD header has no HEIGHT");
  if (points < 0) throw FormatError(path + ": PCD header has no POINTS");
  if (width < 1 || height < 1 || width > kMaxSide || height > kMaxSide)
    throw FormatError(path + ": PCD size WIDTH " + std::to_string(width) + " x HEIGHT " + std::to_string(height) +
                      " is out of range (expected 1.." + std::to_string(kMaxSide) + " each)");
  if (points != width * height)
    throw FormatError(path + ": PCD header says POINTS " + std::to_string(points) + " but WIDTH x HEIGHT = " +
                      std::to_string(width * height));
  checkImagePixels(height, width, path + ": PCD HEIGHT x WIDTH");
  h.width = static_cast<int>(width);
  h.height = static_cast<int>(height);
  h.points = static_cast<std::size_t>(points);
  const std::size_t data_bytes = h.points * h.point_step;
  if (data_bytes > kMaxDataBytes)
    throw FormatError(path + ": PCD header claims " + std::to_string(data_bytes) + " bytes of point data (more than " +
                      std::to_string(kMaxDataBytes) + ")");
  return h;
}

PcdHeader parseAndCheckPcd(const std::string& bytes, const std::string& path) {
  const PcdHeader h = parsePcdHeader(bytes, path);
  const std::size_t data_bytes = h.points * h.point_step;
  const std::size_t body = bytes.size() - h.data_offset;
  switch (h.encoding) {
    case PcdEncoding::Ascii:
      checkAsciiBody(bytes, h, path);
      break;
    case PcdEncoding::Binary:
      if (body < data_bytes)
        throw FormatError(path + ": truncated binary data: expected " + std::to_string(data_bytes) + " bytes (" +
                          std::to_string(h.points) + " points x " + std::to_string(h.point_step) +
                          ") after byte offset " + std::to_string(h.data_offset) + ", found " + std::to_string(body));
      break;
    case PcdEncoding::BinaryCompressed: {
      if (body < 8)
        throw FormatError(path + ": truncated binary_compressed data: expected 8 size bytes at byte offset " +
                          std::to_string(h.data_offset) + ", found " + std::to_string(body));
      const std::size_t compressed = readLe32(bytes, h.data_offset);
      const std::size_t uncompressed = readLe32(bytes, h.data_offset + 4);
      if (uncompressed != data_bytes)
        throw FormatError(path + ": binary_compressed data claims " + std::to_string(uncompressed) +
                          " uncompressed bytes, the header needs " + std::to_string(data_bytes));
      if (body - 8 < compressed)
        throw FormatError(path + ": truncated binary_compressed data: expected " + std::to_string(compressed) +
                          " compressed bytes after byte offset " + std::to_string(h.data_offset + 8) + ", found " +
                          std::to_string(body - 8));
      if (data_bytes > 0 && (compressed == 0 || compressed * kMaxLzfRatio < data_bytes))
        throw FormatError(path + ": binary_compressed data: " + std::to_string(compressed) +
                          " compressed bytes cannot hold " + std::to_string(data_bytes) + " bytes");
      break;
    }
  }
  return h;
}

bool isFloat(SampleType t) { return t == SampleType::F32 || t == SampleType::F64; }

double sampleMin(SampleType t) {
  switch (t) {
    case SampleType::U8:
    case SampleType::U16:
    case SampleType::U32: return 0.0;
    case SampleType::I8: return std::numeric_limits<std::int8_t>::min();
    case SampleType::I16: return std::numeric_limits<std::int16_t>::min();
    case SampleType::I32: return std::numeric_limits<std::int32_t>::min();
    case SampleType::F32: return -std::numeric_limits<float>::max();
    case SampleType::F64: return -std::numeric_limits<double>::max();
  }
  return 0.0;
}

double sampleMax(SampleType t) {
  switch (t) {
    case SampleType::U8: return std::numeric_limits<std::uint8_t>::max();
    case SampleType::U16: return std::numeric_limits<std::uint16_t>::max();
    case SampleType::U32: return std::numeric_limits<std::uint32_t>::max();
    case SampleType::I8: return std::numeric_limits<std::int8_t>::max();
    case SampleType::I16: return std::numeric_limits<std::int16_t>::max();
    case SampleType::I32: return std::numeric_limits<std::int32_t>::max();
    case SampleType::F32: return std::numeric_limits<float>::max();
    case SampleType::F64: return std::numeric_limits<double>::max();
  }
  return 0.0;
}

std::string sampleProblem(double v, SampleType t) {
  if (isFloat(t)) {
    if (!std::isfinite(v)) return {};
    if (v < sampleMin(t) || v > sampleMax(t)) return "does not fit type " + toString(t);
    return {};
  }
  if (std::isnan(v)) return "is NaN, which type " + toString(t) + " cannot store";
  if (v != std::floor(v)) return "is not an integer (type " + toString(t) + ")";
  if (v < sampleMin(t) || v > sampleMax(t))
    return "is outside [" + num(sampleMin(t)) + ", " + num(sampleMax(t)) + "] of type " + toString(t);
  return {};
}

double loadSample(const std::uint8_t* p, SampleType t) {
  switch (t) {
    case SampleType::U8: { std::uint8_t v; std::memcpy(&v, p, 1); return v; }
    case SampleType::I8: { std::int8_t v; std::memcpy(&v, p, 1); return v; }
    case SampleType::U16: { std::uint16_t v; std::memcpy(&v, p, 2); return v; }
    case SampleType::I16: { std::int16_t v; std::memcpy(&v, p, 2); return v; }
    case SampleType::U32: { std::uint32_t v; std::memcpy(&v, p, 4); return v; }
    case SampleType::I32: { std::int32_t v; std::memcpy(&v, p, 4); return v; }
    case SampleType::F32: { float v; std::memcpy(&v, p, 4); return static_cast<double>(v); }
    case SampleType::F64: { double v; std::memcpy(&v, p, 8); return v; }
  }
  return 0.0;
}

void storeSample(std::uint8_t* p, SampleType t, double v) {
  switch (t) {
    case SampleType::U8: { const auto x = static_cast<std::uint8_t>(v); std::memcpy(p, &x, 1); return; }
    case SampleType::I8: { const auto x = static_cast<std::int8_t>(v); std::memcpy(p, &x, 1); return; }
    case SampleType::U16: { const auto x = static_cast<std::uint16_t>(v); std::memcpy(p, &x, 2); return; }
    case SampleType::I16: { const auto x = static_cast<std::int16_t>(v); std::memcpy(p, &x, 2); return; }
    case SampleType::U32: { const auto x = static_cast<std::uint32_t>(v); std::memcpy(p, &x, 4); return; }
    case SampleType::I32: { const auto x = static_cast<std::int32_t>(v); std::memcpy(p, &x, 4); return; }
    case SampleType::F32: { const auto x = static_cast<float>(v); std::memcpy(p, &x, 4); return; }
    case SampleType::F64: { std::memcpy(p, &v, 8); return; }
  }
}

void checkInvalidValue(const std::optional<double>& invalid, double lo, double hi, const std::string& path) {
  if (!invalid) return;
  const double v = *invalid;
  if (!(v >= lo && v <= hi) || v != std::floor(v))
    throw InputError(path + ": invalid_value " + num(v) + " cannot be stored (expected an integer in [" + num(lo) +
                     ", " + num(hi) + "])");
}

double integerSampleFor(const RangeImage& image, std::size_t i, const std::optional<double>& invalid, double lo,
                        double hi, const std::string& path) {
  if (!image.valid[i]) {
    if (!invalid)
      throw FormatError(path + ": pixel " + pixelName(i, image.cols) +
                        " is invalid but no invalid_value is set to store it");
    return *invalid;
  }
  const double v = image.range[i];
  if (std::isnan(v)) throw FormatError(path + ": pixel " + pixelName(i, image.cols) + " is valid but its range is NaN");
  if (v != std::floor(v) || v < lo || v > hi)
    throw FormatError(path + ": pixel " + pixelName(i, image.cols) + " has range " + num(v) +
                      ", expected an integer in [" + num(lo) + ", " + num(hi) + "]");
  if (invalid && v == *invalid)
    throw FormatError(path + ": pixel " + pixelName(i, image.cols) + " is valid but its range " + num(v) +
                      " equals invalid_value (it would read back as invalid)");
  return v;
}

std::string pixelName(std::size_t index, int cols) {
  const auto c = static_cast<std::size_t>(cols);
  return "(row " + std::to_string(index / c) + ", col " + std::to_string(index % c) + ")";
}

std::string lower(std::string s) {
  for (auto& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

std::string num(double v) {
  std::ostringstream ss;
  ss.precision(17);
  ss << v;
  return ss.str();
}

}  // namespace io_detail
}  // namespace rangenav
