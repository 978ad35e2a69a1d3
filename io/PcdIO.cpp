/// \file PcdIO.cpp
/// PCD range images, calibrated clouds and ground truth through pcl::PCDReader/PCDWriter.
/// Every header is parsed and checked by io_detail::parseAndCheckPcd first, so PCL only ever
/// sees files it reads correctly; its return codes are still checked, and its console output is
/// silenced while it runs (libraries do not print).
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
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
    std::istringstream in(file.bytes);
    rc = reader.readHeader(in, cloud, origin, orientation, version, data_type, data_idx);
    if (rc >= 0 && data_idx != h.data_offset) rc = -2;
    if (rc >= 0) {
      if (data_type == 0) {
        in.clear();
        in.seekg(static_cast<std::streamoff>(data_idx));
        rc = reader.readBodyASCII(in, cloud, version);
      } else {
        rc = reader.readBodyBinary(reinterpret_cast<const unsigned char*>(file.bytes.data()), cloud, version,
                                   data_type == 2, data_idx);
      }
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
      std::ostringstream os;
      {
        silencePclConsole();
        rc = writer.writeBinaryCompressed(os, cloud, origin, orientation);
      }
      if (rc != 0) throw fail();
      writeFileAtomically(path, os.str());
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
