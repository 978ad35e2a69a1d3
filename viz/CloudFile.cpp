/// \file CloudFile.cpp
/// The label and rgb fields of a PCD, read with pcl::PCDReader after io has checked the file.
#include "viz/CloudFile.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>

#include <cstring>

#include "core/Error.hpp"
#include "io/CloudIO.hpp"
#include "io/PclConsole.hpp"

namespace rangenav::viz {
namespace {

const pcl::PCLPointField* findField(const pcl::PCLPointCloud2& c, const std::string& name) {
  for (const auto& f : c.fields)
    if (f.name == name) return &f;
  return nullptr;
}

std::uint64_t readInteger(const std::uint8_t* p, std::uint8_t type, bool& ok) {
  ok = true;
  switch (type) {
    case pcl::PCLPointField::UINT8: return *p;
    case pcl::PCLPointField::UINT16: { std::uint16_t v; std::memcpy(&v, p, 2); return v; }
    case pcl::PCLPointField::UINT32: { std::uint32_t v; std::memcpy(&v, p, 4); return v; }
    case pcl::PCLPointField::INT8: { std::int8_t v; std::memcpy(&v, p, 1); ok = v >= 0; return ok ? v : 0; }
    case pcl::PCLPointField::INT16: { std::int16_t v; std::memcpy(&v, p, 2); ok = v >= 0; return ok ? v : 0; }
    case pcl::PCLPointField::INT32: { std::int32_t v; std::memcpy(&v, p, 4); ok = v >= 0; return ok ? v : 0; }
    default: ok = false; return 0;
  }
}

}  // namespace

CloudFile readCloudFile(const std::string& path) {
  CloudFile out;
  out.cloud = readCloudPcd(path);  // checks the file thoroughly first; PCL then reads a sound file

  pcl::PCLPointCloud2 c;
  {
    silencePclConsole();
    pcl::PCDReader reader;
    if (reader.read(path, c) != 0) throw FormatError(path + ": PCL cannot read this PCD file");
  }
  const std::size_t n = static_cast<std::size_t>(c.width) * c.height;
  if (n != out.cloud.size())
    throw FormatError(path + ": PCL read " + std::to_string(n) + " points, expected " + std::to_string(out.cloud.size()));
  out.has_intensity = findField(c, "intensity") != nullptr;

  if (const pcl::PCLPointField* f = findField(c, "label")) {
    std::vector<std::uint32_t> label(n);
    for (std::size_t i = 0; i < n; ++i) {
      bool ok = false;
      const std::uint64_t v = readInteger(&c.data[i * c.point_step + f->offset], f->datatype, ok);
      if (!ok || v > 0xffffffffu)
        throw FormatError(path + ": field 'label' must hold non-negative integers (point " + std::to_string(i) + ")");
      label[i] = static_cast<std::uint32_t>(v);
    }
    out.label = std::move(label);
  }
  const pcl::PCLPointField* f = findField(c, "rgb");
  if (f == nullptr) f = findField(c, "rgba");
  if (f != nullptr) {
    const bool four_bytes = f->count == 1 && (f->datatype == pcl::PCLPointField::FLOAT32 ||
                                              f->datatype == pcl::PCLPointField::UINT32 ||
                                              f->datatype == pcl::PCLPointField::INT32);
    if (!four_bytes) throw FormatError(path + ": field '" + f->name + "' must be one 4-byte value (PCL's packed colour)");
    std::vector<Rgb8> rgb(n);
    for (std::size_t i = 0; i < n; ++i) {
      std::uint32_t v;
      std::memcpy(&v, &c.data[i * c.point_step + f->offset], 4);
      rgb[i] = {static_cast<std::uint8_t>((v >> 16) & 0xff), static_cast<std::uint8_t>((v >> 8) & 0xff),
                static_cast<std::uint8_t>(v & 0xff)};
    }
    out.rgb = std::move(rgb);
  }
  return out;
}

}  // namespace rangenav::viz
