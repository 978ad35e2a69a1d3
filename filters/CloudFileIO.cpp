/// \file CloudFileIO.cpp
/// PLY clouds through pcl::PLYReader.
#include "filters/CloudFileIO.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/ply_io.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "io/PclConsole.hpp"

namespace rangenav {

namespace {

const pcl::PCLPointField* fieldOf(const pcl::PCLPointCloud2& c, const std::string& name) {
  for (const auto& f : c.fields)
    if (f.name == name) return &f;
  return nullptr;
}

double load(const std::uint8_t* p, std::uint8_t type, const std::string& path, const std::string& name) {
  switch (type) {
    case pcl::PCLPointField::INT8: { std::int8_t v; std::memcpy(&v, p, 1); return v; }
    case pcl::PCLPointField::UINT8: { std::uint8_t v; std::memcpy(&v, p, 1); return v; }
    case pcl::PCLPointField::INT16: { std::int16_t v; std::memcpy(&v, p, 2); return v; }
    case pcl::PCLPointField::UINT16: { std::uint16_t v; std::memcpy(&v, p, 2); return v; }
    case pcl::PCLPointField::INT32: { std::int32_t v; std::memcpy(&v, p, 4); return v; }
    case pcl::PCLPointField::UINT32: { std::uint32_t v; std::memcpy(&v, p, 4); return v; }
    case pcl::PCLPointField::FLOAT32: { float v; std::memcpy(&v, p, 4); return v; }
    case pcl::PCLPointField::FLOAT64: { double v; std::memcpy(&v, p, 8); return v; }
    default: break;
  }
  throw FormatError(path + ": PLY property '" + name + "' has unsupported type " + std::to_string(type));
}

}  // namespace

bool looksLikePly(const std::string& head) {
  return head.size() >= 4 && head.compare(0, 3, "ply") == 0 && (head[3] == '\n' || head[3] == '\r');
}

OrganizedCloud readPlyCloud(const std::string& path) {
  requireRegularFile(path);
  silencePclConsole();
  pcl::PCLPointCloud2 c;
  pcl::PLYReader reader;
  int rc = -1;
  try {
    rc = reader.read(path, c);
  } catch (const std::exception& e) {
    throw FormatError(path + ": cannot read PLY: " + e.what());
  }
  if (rc < 0) throw FormatError(path + ": pcl::PLYReader cannot read this PLY file (malformed header or data)");
  const pcl::PCLPointField* f[4] = {fieldOf(c, "x"), fieldOf(c, "y"), fieldOf(c, "z"), fieldOf(c, "intensity")};
  if (!f[0] || !f[1] || !f[2]) throw FormatError(path + ": PLY has no x, y, z vertex properties");
  const std::size_t n = static_cast<std::size_t>(c.width) * c.height;
  if (c.data.size() < n * c.point_step) throw FormatError(path + ": PLY data shorter than its vertex count");
  OrganizedCloud out;
  out.rows = static_cast<int>(c.height);
  out.cols = static_cast<int>(c.width);
  out.points.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* p = c.data.data() + i * c.point_step;
    float v[4] = {0, 0, 0, std::numeric_limits<float>::quiet_NaN()};
    for (int k = 0; k < 4; ++k)
      if (f[k]) v[k] = static_cast<float>(load(p + f[k]->offset, f[k]->datatype, path, f[k]->name));
    out.points[i] = CloudPoint{v[0], v[1], v[2], v[3]};
  }
  return out;
}

}  // namespace rangenav
