/// \file PcdIO.cpp
/// PCD range images, calibrated clouds and ground truth through pcl::PCDReader/PCDWriter.
/// Every header is parsed and checked by io_detail::parseAndCheckPcd first, so PCL only ever
/// sees files it reads correctly; its return codes are still checked, and its console output is
/// silenced while it runs (libraries do not print).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <new>
#include <sstream>
#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>

#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "io/CloudIO.hpp"
#include "io/Detail.hpp"
#include "io/PclConsole.hpp"
#include "io/PclDetail.hpp"
#include "io/RangeIO.hpp"

namespace rangenav {

void silencePclConsole() {
  static std::once_flag once;
  std::call_once(once, [] { pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS); });
}

namespace {

using io_detail::num;
using io_detail::pclField;
using io_detail::pclType;
using io_detail::PcdHeader;
using io_detail::sampleTypeOf;
using io_detail::pixelName;

/// The file's bytes, read once, with its checked header.
struct PcdFile {
  std::string bytes;
  PcdHeader header;
};

/// Reads the file, checks the header and the body (no PCL involved yet).
PcdFile checkedPcd(const std::string& path) {
  PcdFile f;
  f.bytes = readFile(path);
  f.header = io_detail::parseAndCheckPcd(f.bytes, path);
  return f;
}

/// Decodes the (already checked) bytes with PCL, from memory, and checks that PCL saw what the
/// header says.
pcl::PCLPointCloud2 pclRead(const PcdFile& file, const std::string& path) {
  const PcdHeader& h = file.header;
  pcl::PCLPointCloud2 cloud;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int version = 0, data_type = 0;
  unsigned int data_idx = 0;
  int rc = 0;
  {
    silencePclConsole();
    pcl::PCDReader reader;
    // PCL gets the header alone: its header loop does not stop at the DATA line but reads on into
    // the body, where binary bytes spelling "COLUMNS ..." redefined the fields (and the bytes PCL
    // then copied, past the end of the buffer) and a lone "DATA" threw std::out_of_range (both
    // found by fuzz_pcd).
    std::istringstream head(file.bytes.substr(0, h.data_offset));
    try {
      rc = reader.readHeader(head, cloud, origin, orientation, version, data_type, data_idx);
      // PCL read another header than ours: do not let it read a body of another size. Its body
      // readers copy cloud.data.size() bytes, which readHeader sized at the POINTS line.
      if (rc >= 0 && (data_idx != h.data_offset || cloud.point_step != h.point_step ||
                      cloud.width != static_cast<std::uint32_t>(h.width) ||
                      cloud.height != static_cast<std::uint32_t>(h.height) ||
                      cloud.data.size() != static_cast<std::size_t>(h.point_step) * h.points))
        rc = -2;
      if (rc >= 0) {
        if (data_type == 0) {
          std::istringstream in(file.bytes);
          in.seekg(static_cast<std::streamoff>(data_idx));
          rc = reader.readBodyASCII(in, cloud, version);
        } else {
          rc = reader.readBodyBinary(reinterpret_cast<const unsigned char*>(file.bytes.data()), cloud, version,
                                     data_type == 2, data_idx);
        }
      }
    } catch (const std::bad_alloc&) {
      throw;
    } catch (const std::exception& e) {
      throw FormatError(path + ": PCL could not read the PCD data (pcl::PCDReader: " + e.what() + ")");
    }
  }
  if (rc < 0) throw FormatError(path + ": PCL could not read the PCD data (pcl::PCDReader returned " + std::to_string(rc) + ")");
  if (cloud.width != static_cast<std::uint32_t>(h.width) || cloud.height != static_cast<std::uint32_t>(h.height) ||
      cloud.data.size() != static_cast<std::size_t>(cloud.point_step) * h.points)
    throw FormatError(path + ": PCL read " + std::to_string(cloud.width) + "x" + std::to_string(cloud.height) +
                      " points (" + std::to_string(cloud.data.size()) + " bytes), the header says " +
                      std::to_string(h.width) + "x" + std::to_string(h.height));
  return cloud;
}

/// LZF (Marc Lehmann's format, as pcl::lzfDecompress and every PCD reader decode it) of
/// in[0, n) into out, which must hold lzfBound(n) bytes; returns the bytes written. Greedy
/// matching of 4 bytes or more on a hash, stepping faster (up to 32 bytes) through data that does
/// not repeat (float coordinates mostly do not; NaN holes and flat intensity do): on a room
/// cloud about twice as fast as liblzf's encoder (pcl::lzfCompress) for a 3 % larger output.
/// The stream:
///   literal run:    000LLLLL, then L + 1 bytes (1..32)
///   back reference: LLLooooo [L == 7: one more length byte] oooooooo; copies length + 2 bytes
///                   (3..264) from distance o + 1 (1..8192) back.
std::size_t lzfBound(std::size_t n) { return n + n / 32 + 16; }

std::size_t lzfEncode(const std::uint8_t* in, std::size_t n, std::uint8_t* out) {
  constexpr int kHashBits = 14;
  constexpr std::size_t kMaxDistance = 8192, kMaxMatch = 264, kMaxStep = 32, kMinMatch = 4;
  constexpr std::uint32_t kMatchMask = 0xFFFFFFFFu;
  std::vector<std::uint32_t> table(std::size_t{1} << kHashBits, 0);
  std::uint8_t* op = out;
  auto literals = [&](const std::uint8_t* from, const std::uint8_t* to) {
    while (from < to) {
      const std::size_t run = std::min<std::size_t>(32, static_cast<std::size_t>(to - from));
      *op++ = static_cast<std::uint8_t>(run - 1);
      std::memcpy(op, from, run);
      op += run;
      from += run;
    }
  };
  auto load32 = [](const std::uint8_t* p) {
    std::uint32_t v;
    std::memcpy(&v, p, 4);
    return v;
  };
  const std::uint8_t* ip = in;
  const std::uint8_t* anchor = in;
  const std::uint8_t* const end = in + n;
  while (n >= 4 && ip + 4 <= end) {
    const std::uint32_t seq = load32(ip) & kMatchMask;
    const std::uint32_t h = (seq * 2654435761u) >> (32 - kHashBits);
    const std::uint8_t* ref = in + table[h];
    table[h] = static_cast<std::uint32_t>(ip - in);
    const std::size_t dist = static_cast<std::size_t>(ip - ref);
    if (dist == 0 || dist > kMaxDistance || (load32(ref) & kMatchMask) != seq) {
      ip += 1 + std::min<std::size_t>(static_cast<std::size_t>(ip - anchor) >> 5, kMaxStep - 1);  // no repeats here: step faster
      continue;
    }
    std::size_t len = kMinMatch;
    const std::size_t max_len = std::min<std::size_t>(kMaxMatch, static_cast<std::size_t>(end - ip));
    while (len < max_len && ref[len] == ip[len]) ++len;
    literals(anchor, ip);
    const std::size_t code = len - 2, off = dist - 1;
    if (code < 7) {
      *op++ = static_cast<std::uint8_t>((code << 5) | (off >> 8));
    } else {
      *op++ = static_cast<std::uint8_t>((7u << 5) | (off >> 8));
      *op++ = static_cast<std::uint8_t>(code - 7);
    }
    *op++ = static_cast<std::uint8_t>(off & 0xff);
    ip += len;
    anchor = ip;
  }
  literals(anchor, end);
  return static_cast<std::size_t>(op - out);
}

/// The file bytes pcl::PCDWriter::writeBinaryCompressed writes for `cloud` after `header`: "DATA
/// binary_compressed", the fields one after another (all x, then all y, ...: field-major, which
/// compresses better), LZF-compressed (lzfEncode), preceded by the compressed and the
/// uncompressed size (uint32, little-endian). Built straight into one buffer (PCL's own writer
/// copies its result byte by byte through an ostream_iterator).
std::string binaryCompressedBytes(const std::string& header, const pcl::PCLPointCloud2& cloud, const std::string& path) {
  struct Plane {
    std::size_t offset, size;  // [bytes] within a point; per point
  };
  std::vector<Plane> planes;
  std::size_t point_bytes = 0;
  for (const auto& f : cloud.fields) {
    if (f.name == "_") continue;  // padding, as PCL skips it
    planes.push_back({f.offset, static_cast<std::size_t>(f.count) * pcl::getFieldSize(f.datatype)});
    point_bytes += planes.back().size;
  }
  const std::size_t n = static_cast<std::size_t>(cloud.width) * cloud.height;
  const std::size_t raw_size = n * point_bytes;
  if (raw_size * 3 / 2 > std::numeric_limits<std::uint32_t>::max())
    throw InputError(path + ": " + std::to_string(raw_size) + " bytes of points are too many for a binary_compressed PCD (at most " +
                     std::to_string(std::numeric_limits<std::uint32_t>::max() / 3 * 2) + ")");
  std::vector<char> soa(raw_size);
  std::size_t plane_start = 0;
  for (const Plane& pl : planes) {
    char* dst = soa.data() + plane_start;
    const std::uint8_t* src = cloud.data.data() + pl.offset;
    if (pl.size == 4) {
      for (std::size_t i = 0; i < n; ++i) std::memcpy(dst + 4 * i, src + i * cloud.point_step, 4);
    } else {
      for (std::size_t i = 0; i < n; ++i) std::memcpy(dst + pl.size * i, src + i * cloud.point_step, pl.size);
    }
    plane_start += pl.size * n;
  }
  static const std::string data_line = "DATA binary_compressed\n";
  std::string bytes;
  bytes.resize(header.size() + data_line.size() + 8 + lzfBound(raw_size));
  char* out = bytes.data();
  std::memcpy(out, header.data(), header.size());
  std::memcpy(out + header.size(), data_line.data(), data_line.size());
  char* sizes = out + header.size() + data_line.size();
  std::uint32_t compressed = 0;
  if (raw_size != 0) {
    compressed = static_cast<std::uint32_t>(
        lzfEncode(reinterpret_cast<const std::uint8_t*>(soa.data()), raw_size, reinterpret_cast<std::uint8_t*>(sizes + 8)));
  }
  const auto raw32 = static_cast<std::uint32_t>(compressed == 0 ? 0 : raw_size);
  std::memcpy(sizes, &compressed, 4);
  std::memcpy(sizes + 4, &raw32, 4);
  bytes.resize(header.size() + data_line.size() + 8 + compressed);
  return bytes;
}

/// Writes `cloud` to `path` atomically with the requested encoding. Binary and compressed
/// files are produced in memory (PCL's file writers leave zero padding after the data and
/// create binary files with mode 0600); ASCII goes through PCL's file writer.
void pclWrite(const std::string& path, const pcl::PCLPointCloud2& cloud, PcdEncoding encoding, int ascii_precision) {
  const Eigen::Vector4f origin = Eigen::Vector4f::Zero();
  const Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
  pcl::PCDWriter writer;
  int rc = 0;
  auto fail = [&] {
    return IoError(path + ": PCL could not write the " + toString(encoding) + " PCD (pcl::PCDWriter returned " +
                   std::to_string(rc) + ")");
  };
  switch (encoding) {
    case PcdEncoding::Ascii:
      writeAtomically(path, [&](const std::string& tmp) {
        {
          silencePclConsole();
          rc = writer.writeASCII(tmp, cloud, origin, orientation, ascii_precision);
        }
        if (rc != 0) throw fail();
      });
      return;
    case PcdEncoding::Binary: {
      std::string bytes;
      {
        silencePclConsole();
        bytes = writer.generateHeaderBinary(cloud, origin, orientation);
      }
      bytes += "DATA binary\n";
      bytes.append(reinterpret_cast<const char*>(cloud.data.data()), cloud.data.size());
      writeFileAtomically(path, bytes);
      return;
    }
    case PcdEncoding::BinaryCompressed: {
      std::ostringstream header;
      {
        silencePclConsole();
        rc = writer.generateHeaderBinaryCompressed(header, cloud, origin, orientation);
      }
      if (rc != 0) throw fail();
      writeFileAtomically(path, binaryCompressedBytes(header.str(), cloud, path));
      return;
    }
  }
}

/// An empty organized PCLPointCloud2 with the given fields, laid out back to back.
pcl::PCLPointCloud2 makeCloud(int rows, int cols, const std::vector<std::pair<std::string, SampleType>>& fields) {
  pcl::PCLPointCloud2 cloud;
  cloud.width = static_cast<std::uint32_t>(cols);
  cloud.height = static_cast<std::uint32_t>(rows);
  cloud.is_bigendian = false;
  std::uint32_t offset = 0;
  for (const auto& [name, type] : fields) {
    pcl::PCLPointField f;
    f.name = name;
    f.offset = offset;
    f.datatype = pclType(type);
    f.count = 1;
    cloud.fields.push_back(f);
    offset += static_cast<std::uint32_t>(sampleSize(type));
  }
  cloud.point_step = offset;
  cloud.row_step = offset * cloud.width;
  cloud.data.assign(static_cast<std::size_t>(cloud.row_step) * cloud.height, 0);
  return cloud;
}

/// ASCII digits that make every float type read back bit-exactly.
int asciiPrecision(const std::vector<SampleType>& types) {
  for (auto t : types)
    if (t == SampleType::F64) return std::numeric_limits<double>::max_digits10;
  return std::numeric_limits<float>::max_digits10;
}

void checkCloud(const OrganizedCloud& cloud, const std::string& path) {
  if (cloud.rows < 1 || cloud.cols < 1)
    throw InputError(path + ": cloud size " + std::to_string(cloud.rows) + "x" + std::to_string(cloud.cols) + " is empty");
  if (cloud.points.size() != static_cast<std::size_t>(cloud.rows) * static_cast<std::size_t>(cloud.cols))
    throw InputError(path + ": cloud has " + std::to_string(cloud.points.size()) + " points, expected rows x cols = " +
                     std::to_string(cloud.rows) + "x" + std::to_string(cloud.cols));
}

void storeFloat(std::uint8_t* p, float v) { std::memcpy(p, &v, sizeof v); }

}  // namespace

RangeImage readRangePcd(const std::string& path, const RangeReadOptions& options) {
  const PcdFile file = checkedPcd(path);
  const PcdHeader& h = file.header;
  const auto* rf = h.find("range");
  if (!rf) throw FormatError(path + ": PCD has no 'range' field (fields: " + h.fieldList() + ")");
  if (rf->count != 1) throw FormatError(path + ": field 'range' has COUNT " + std::to_string(rf->count) + ", expected 1");
  if (h.height == 1 && h.width > 1)
    throw FormatError(path + ": unorganized PCD (HEIGHT 1, WIDTH " + std::to_string(h.width) +
                      "): a range image needs WIDTH = cols and HEIGHT = rows");
  const pcl::PCLPointCloud2 cloud = pclRead(file, path);
  const auto* range_field = pclField(cloud, "range", path);
  const auto* intensity_field = pclField(cloud, "intensity", path);
  if (!range_field) throw FormatError(path + ": PCL found no 'range' field");

  RangeImage image(h.height, h.width);
  image.range_type = sampleTypeOf(*range_field, path);
  if (intensity_field) {
    image.intensity_type = sampleTypeOf(*intensity_field, path);
    image.intensity.assign(image.size(), 0.0);
  }
  const bool float_range = io_detail::isFloat(image.range_type);
  for (std::size_t i = 0; i < image.size(); ++i) {
    const std::uint8_t* point = cloud.data.data() + i * cloud.point_step;
    const double r = io_detail::loadSample(point + range_field->offset, image.range_type);
    image.range[i] = r;
    image.valid[i] = float_range ? (std::isfinite(r) ? 1 : 0)
                                 : ((options.invalid_value && r == *options.invalid_value) ? 0 : 1);
    if (intensity_field) image.intensity[i] = io_detail::loadSample(point + intensity_field->offset, image.intensity_type);
  }
  return image;
}

void writeRangePcd(const std::string& path, const RangeImage& image, const RangeWriteOptions& options) {
  image.checkConsistent(path);
  if (image.rows == 1 && image.cols > 1)
    throw InputError(path + ": a 1-row image cannot be written as PCD (HEIGHT 1 reads as an unorganized cloud)");
  const SampleType rt = image.range_type;
  const SampleType it = image.intensity_type;
  const bool float_range = io_detail::isFloat(rt);
  if (!float_range) io_detail::checkInvalidValue(options.invalid_value, io_detail::sampleMin(rt), io_detail::sampleMax(rt), path);

  std::vector<std::pair<std::string, SampleType>> fields{{"range", rt}};
  if (image.hasIntensity()) fields.emplace_back("intensity", it);
  pcl::PCLPointCloud2 cloud = makeCloud(image.rows, image.cols, fields);
  for (std::size_t i = 0; i < image.size(); ++i) {
    std::uint8_t* point = cloud.data.data() + i * cloud.point_step;
    double r = image.range[i];
    if (!float_range) {
      r = io_detail::integerSampleFor(image, i, options.invalid_value, io_detail::sampleMin(rt), io_detail::sampleMax(rt), path);
    } else if (image.valid[i]) {
      if (!std::isfinite(r))
        throw FormatError(path + ": pixel " + pixelName(i, image.cols) + " is valid but its range is " + num(r));
      const std::string problem = io_detail::sampleProblem(r, rt);
      if (!problem.empty()) throw FormatError(path + ": pixel " + pixelName(i, image.cols) + ": range " + num(r) + " " + problem);
    } else if (std::isfinite(r)) {
      r = std::numeric_limits<double>::quiet_NaN();  // invalid: NaN (a non-finite value is kept bit for bit)
    }
    io_detail::storeSample(point, rt, r);
    if (image.hasIntensity()) {
      const double v = image.intensity[i];
      const std::string problem = io_detail::sampleProblem(v, it);
      if (!problem.empty())
        throw FormatError(path + ": pixel " + pixelName(i, image.cols) + ": intensity " + num(v) + " " + problem);
      io_detail::storeSample(point + cloud.fields[1].offset, it, v);
    }
  }
  cloud.is_dense = image.validCount() == image.size();
  std::vector<SampleType> types{rt};
  if (image.hasIntensity()) types.push_back(it);
  pclWrite(path, cloud, options.encoding, asciiPrecision(types));
}

void writeCloudPcd(const std::string& path, const OrganizedCloud& in, PcdEncoding encoding) {
  checkCloud(in, path);
  pcl::PCLPointCloud2 cloud = makeCloud(in.rows, in.cols,
                                        {{"x", SampleType::F32}, {"y", SampleType::F32}, {"z", SampleType::F32},
                                         {"intensity", SampleType::F32}});
  for (std::size_t i = 0; i < in.size(); ++i) {
    std::uint8_t* point = cloud.data.data() + i * cloud.point_step;
    const CloudPoint& p = in.points[i];
    storeFloat(point + 0, p.x);
    storeFloat(point + 4, p.y);
    storeFloat(point + 8, p.z);
    storeFloat(point + 12, p.intensity);
  }
  cloud.is_dense = false;
  pclWrite(path, cloud, encoding, std::numeric_limits<float>::max_digits10);
}

void writeTruthPcd(const std::string& path, const OrganizedCloud& xyz, const std::vector<std::uint32_t>& label,
                   PcdEncoding encoding) {
  checkCloud(xyz, path);
  if (label.size() != xyz.size())
    throw InputError(path + ": " + std::to_string(label.size()) + " labels for " + std::to_string(xyz.size()) + " points");
  pcl::PCLPointCloud2 cloud = makeCloud(xyz.rows, xyz.cols,
                                        {{"x", SampleType::F32}, {"y", SampleType::F32}, {"z", SampleType::F32},
                                         {"label", SampleType::U32}});
  for (std::size_t i = 0; i < xyz.size(); ++i) {
    std::uint8_t* point = cloud.data.data() + i * cloud.point_step;
    storeFloat(point + 0, xyz.points[i].x);
    storeFloat(point + 4, xyz.points[i].y);
    storeFloat(point + 8, xyz.points[i].z);
    std::memcpy(point + 12, &label[i], sizeof(std::uint32_t));
  }
  cloud.is_dense = false;
  pclWrite(path, cloud, encoding, std::numeric_limits<float>::max_digits10);
}

namespace io_detail {

void readPcdCloud(const std::string& path, const CloudReadOptions& options, CloudFileData& data) {
  const PcdFile file = checkedPcd(path);
  const PcdHeader& h = file.header;
  for (const char* name : {"x", "y", "z"})
    if (!h.find(name))
      throw FormatError(path + ": PCD has no '" + std::string(name) + "' field (fields: " + h.fieldList() +
                        "; a cloud needs x, y, z)");
  data.format = CloudFormat::Pcd;
  data.encoding = toString(h.encoding);
  decodeCloud(pclRead(file, path), path, options, data);
}

}  // namespace io_detail

OrganizedCloud readCloudPcd(const std::string& path) {
  CloudFileData data;
  io_detail::readPcdCloud(path, {}, data);
  return std::move(data.cloud);
}

}  // namespace rangenav
