/// \file CloudFile.cpp
/// Cloud files of every format: detection by content, the one field lookup and typed decoder
/// for PCL-read files (PCD, PLY), PLY through pcl::PLYReader, XYZ text, the writers of PLY and
/// XYZ, the choice of format and of what happens to invalid points, and header-only probes.
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/ply_io.h>

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <system_error>

#include "core/Paths.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "io/CloudIO.hpp"
#include "io/Detail.hpp"
#include "io/PclConsole.hpp"
#include "io/PclDetail.hpp"

namespace rangenav {

std::string toString(CloudFormat f) {
  switch (f) {
    case CloudFormat::Pcd: return "pcd";
    case CloudFormat::Ply: return "ply";
    case CloudFormat::Xyz: return "xyz";
  }
  return "?";
}

CloudFormat cloudFormatFromString(const std::string& name, const std::string& what) {
  const std::string n = io_detail::lower(name);
  if (n == "pcd") return CloudFormat::Pcd;
  if (n == "ply") return CloudFormat::Ply;
  if (n == "xyz" || n == "asc" || n == "txt") return CloudFormat::Xyz;
  throw InputError(what + ": unknown cloud format '" + name + "' (expected pcd, ply, xyz or asc)");
}

std::optional<CloudFormat> cloudFormatFromExtension(const std::string& path) {
  const std::string ext = io_detail::lower(extensionOf(path));
  if (ext.empty()) return std::nullopt;
  if (ext == ".pcd") return CloudFormat::Pcd;
  if (ext == ".ply") return CloudFormat::Ply;
  if (ext == ".xyz" || ext == ".asc" || ext == ".txt") return CloudFormat::Xyz;
  throw InputError(path + ": cannot write a cloud with the extension '" + extensionOf(path) +
                   "' (expected .pcd, .ply, .xyz or .asc)");
}

InvalidPoints invalidPointsFromString(const std::string& name, const std::string& what) {
  if (name == "nan") return InvalidPoints::Keep;
  if (name == "drop") return InvalidPoints::Drop;
  throw InputError(what + ": expected drop or nan, got '" + name + "'");
}

std::string toString(InvalidPoints p) { return p == InvalidPoints::Keep ? "nan" : "drop"; }

InvalidPoints defaultInvalidPoints(CloudFormat f) { return f == CloudFormat::Pcd ? InvalidPoints::Keep : InvalidPoints::Drop; }

namespace io_detail {

std::uint8_t pclType(SampleType t) {
  switch (t) {
    case SampleType::U8: return pcl::PCLPointField::UINT8;
    case SampleType::I8: return pcl::PCLPointField::INT8;
    case SampleType::U16: return pcl::PCLPointField::UINT16;
    case SampleType::I16: return pcl::PCLPointField::INT16;
    case SampleType::U32: return pcl::PCLPointField::UINT32;
    case SampleType::I32: return pcl::PCLPointField::INT32;
    case SampleType::F32: return pcl::PCLPointField::FLOAT32;
    case SampleType::F64: return pcl::PCLPointField::FLOAT64;
  }
  return 0;
}

SampleType sampleTypeOf(const pcl::PCLPointField& f, const std::string& path) {
  switch (f.datatype) {
    case pcl::PCLPointField::UINT8: return SampleType::U8;
    case pcl::PCLPointField::INT8: return SampleType::I8;
    case pcl::PCLPointField::UINT16: return SampleType::U16;
    case pcl::PCLPointField::INT16: return SampleType::I16;
    case pcl::PCLPointField::UINT32: return SampleType::U32;
    case pcl::PCLPointField::INT32: return SampleType::I32;
    case pcl::PCLPointField::FLOAT32: return SampleType::F32;
    case pcl::PCLPointField::FLOAT64: return SampleType::F64;
    default: break;
  }
  throw FormatError(path + ": field '" + f.name + "' has unsupported PCL datatype " + std::to_string(f.datatype));
}

const pcl::PCLPointField* pclField(const pcl::PCLPointCloud2& cloud, const std::string& name, const std::string& path) {
  for (const auto& f : cloud.fields) {
    if (f.name != name) continue;
    if (f.count != 1)
      throw FormatError(path + ": field '" + name + "' has COUNT " + std::to_string(f.count) + ", expected 1");
    if (static_cast<std::size_t>(f.offset) + pcl::getFieldSize(f.datatype) > cloud.point_step)
      throw FormatError(path + ": field '" + name + "' lies outside the point record");
    return &f;
  }
  return nullptr;
}

void decodeCloud(const pcl::PCLPointCloud2& c, const std::string& path, const CloudReadOptions& options,
                 CloudFileData& data) {
  data.fields.clear();
  std::string list;
  for (const auto& f : c.fields) {
    data.fields.push_back(f.name);
    list += (list.empty() ? "" : " ") + f.name;
  }
  const pcl::PCLPointField* f[4] = {pclField(c, "x", path), pclField(c, "y", path), pclField(c, "z", path),
                                    pclField(c, "intensity", path)};
  for (int k = 0; k < 3; ++k)
    if (!f[k])
      throw FormatError(path + ": no '" + std::string(1, "xyz"[k]) + "' field (fields: " + list + "; a cloud needs x, y, z)");
  const std::size_t n = static_cast<std::size_t>(c.width) * c.height;
  if (c.data.size() < n * c.point_step)
    throw FormatError(path + ": point data holds " + std::to_string(c.data.size()) + " bytes, " + std::to_string(n) +
                      " points need " + std::to_string(n * c.point_step));
  SampleType t[4] = {};
  for (int k = 0; k < 4; ++k)
    if (f[k]) t[k] = sampleTypeOf(*f[k], path);

  OrganizedCloud& out = data.cloud;
  out.rows = static_cast<int>(c.height);
  out.cols = static_cast<int>(c.width);
  out.points.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* point = c.data.data() + i * c.point_step;
    float v[4] = {0, 0, 0, std::numeric_limits<float>::quiet_NaN()};
    for (int k = 0; k < 4; ++k) {
      if (!f[k]) continue;
      if (t[k] == SampleType::F32) std::memcpy(&v[k], point + f[k]->offset, sizeof(float));  // bit for bit
      else v[k] = static_cast<float>(loadSample(point + f[k]->offset, t[k]));
    }
    out.points[i] = CloudPoint{v[0], v[1], v[2], v[3]};
  }
  data.has_intensity = f[3] != nullptr;
  if (!options.label_and_colour) return;

  if (const pcl::PCLPointField* lf = pclField(c, "label", path)) {
    const SampleType lt = sampleTypeOf(*lf, path);
    if (isFloat(lt)) throw FormatError(path + ": field 'label' must have an integer type, found " + toString(lt));
    std::vector<std::uint32_t> label(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double v = loadSample(c.data.data() + i * c.point_step + lf->offset, lt);
      if (v < 0) throw FormatError(path + ": field 'label' must hold non-negative integers (point " + std::to_string(i) + ")");
      label[i] = static_cast<std::uint32_t>(v);
    }
    data.label = std::move(label);
  }
  const pcl::PCLPointField* cf = nullptr;
  for (const char* name : {"rgb", "rgba"})
    for (const auto& field : c.fields)
      if (!cf && field.name == name) cf = &field;
  if (cf) {
    const bool four_bytes = cf->count == 1 && (cf->datatype == pcl::PCLPointField::FLOAT32 ||
                                               cf->datatype == pcl::PCLPointField::UINT32 ||
                                               cf->datatype == pcl::PCLPointField::INT32) &&
                            static_cast<std::size_t>(cf->offset) + 4 <= c.point_step;
    if (!four_bytes) throw FormatError(path + ": field '" + cf->name + "' must be one 4-byte value (PCL's packed colour)");
    std::vector<std::uint32_t> rgb(n);
    for (std::size_t i = 0; i < n; ++i) {
      std::uint32_t v;
      std::memcpy(&v, c.data.data() + i * c.point_step + cf->offset, 4);
      rgb[i] = v & 0xffffffu;
    }
    data.rgb = std::move(rgb);
  }
}

// ---- PLY --------------------------------------------------------------------------------------

namespace {

/// The header of a PLY file: its format line and the properties of its vertex element.
struct PlyHeader {
  std::string format;                ///< ascii | binary_little_endian | binary_big_endian
  std::vector<std::string> vertex;   ///< vertex property names
};

PlyHeader parsePlyHeader(const std::string& head, const std::string& path) {
  PlyHeader h;
  std::size_t pos = 0;
  int line_no = 0;
  bool in_vertex = false;
  while (pos < head.size()) {
    const std::size_t eol = head.find('\n', pos);
    if (eol == std::string::npos) break;
    const auto tok = split(head.substr(pos, eol - pos));
    pos = eol + 1;
    ++line_no;
    if (tok.empty()) continue;
    if (tok[0] == "end_header") {
      if (h.format.empty()) throw FormatError(path + ": PLY header has no format line");
      return h;
    }
    if (tok[0] == "format" && tok.size() >= 2) h.format = tok[1];
    else if (tok[0] == "element") in_vertex = tok.size() >= 2 && tok[1] == "vertex";
    else if (tok[0] == "property" && in_vertex && tok.size() >= 3) h.vertex.push_back(tok.back());
  }
  throw FormatError(path + ":" + std::to_string(line_no) + ": PLY header has no end_header line within the first " +
                    std::to_string(head.size()) + " bytes");
}

}  // namespace

void readPlyCloud(const std::string& path, const std::string& head, const CloudReadOptions& options,
                  CloudFileData& data) {
  const PlyHeader h = parsePlyHeader(head, path);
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
  data.format = CloudFormat::Ply;
  data.encoding = h.format;
  decodeCloud(c, path, options, data);
}

// ---- XYZ text ---------------------------------------------------------------------------------

void readXyzCloud(const std::string& path, const CloudReadOptions& options, CloudFileData& data) {
  const std::string bytes = readFile(path);
  std::vector<std::string> names;  // column names, from a comment line or the column count
  std::vector<float> values;       // every number, row by row
  std::size_t pos = 0, line_no = 0, columns = 0;
  while (pos < bytes.size()) {
    std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) eol = bytes.size();
    std::string line = bytes.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    for (char& ch : line)
      if (ch == ',' || ch == ';') ch = ' ';
    auto tok = split(line);
    if (tok.empty()) continue;
    const std::string where = path + ":" + std::to_string(line_no);
    if (tok[0][0] == '#' || tok[0].rfind("//", 0) == 0) {
      if (columns > 0 || !names.empty()) continue;
      tok[0] = tok[0].substr(tok[0][0] == '#' ? 1 : 2);
      if (tok[0].empty()) tok.erase(tok.begin());
      for (auto& t : tok) t = lower(t);
      bool x = false, y = false, z = false;
      for (const auto& t : tok) {
        x = x || t == "x";
        y = y || t == "y";
        z = z || t == "z";
      }
      if (x && y && z) names = tok;
      continue;
    }
    if (columns == 0) {
      columns = tok.size();
      if (names.empty()) {
        if (columns == 3) names = {"x", "y", "z"};
        else if (columns == 4) names = {"x", "y", "z", "intensity"};
        else
          throw FormatError(where + ": " + std::to_string(columns) +
                            " columns; name them in a first line such as '// x y z intensity' (without one, 3 columns "
                            "are x y z and 4 are x y z intensity)");
      } else if (names.size() != columns) {
        throw FormatError(where + ": " + std::to_string(columns) + " columns, the header line names " +
                          std::to_string(names.size()));
      }
    }
    if (tok.size() != columns)
      throw FormatError(where + ": expected " + std::to_string(columns) + " values, found " + std::to_string(tok.size()));
    for (const auto& t : tok) {
      char* end = nullptr;
      const double v = std::strtod(t.c_str(), &end);
      if (end == t.c_str() || *end != '\0') throw FormatError(where + ": expected a number, found '" + t + "'");
      values.push_back(static_cast<float>(v));
    }
  }
  auto column = [&](const std::string& name) -> int {
    for (std::size_t k = 0; k < names.size(); ++k)
      if (names[k] == name) return static_cast<int>(k);
    return -1;
  };
  const std::size_t n = columns ? values.size() / columns : 0;
  const int cx = column("x"), cy = column("y"), cz = column("z"), ci = column("intensity");
  data.format = CloudFormat::Xyz;
  data.encoding = "text";
  data.fields = names;
  data.has_intensity = ci >= 0;
  data.cloud.rows = n ? 1 : 0;
  data.cloud.cols = static_cast<int>(n);
  data.cloud.points.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const float* row = values.data() + i * columns;
    data.cloud.points[i] = CloudPoint{row[cx], row[cy], row[cz], ci >= 0 ? row[ci] : std::numeric_limits<float>::quiet_NaN()};
  }
  if (!options.label_and_colour) return;
  if (const int cl = column("label"); cl >= 0) {
    std::vector<std::uint32_t> label(n);
    for (std::size_t i = 0; i < n; ++i) {
      const float v = values[i * columns + static_cast<std::size_t>(cl)];
      if (!(v >= 0) || v != std::floor(v) || v > 4294967295.0f)
        throw FormatError(path + ": column 'label' must hold non-negative integers (point " + std::to_string(i) + ")");
      label[i] = static_cast<std::uint32_t>(v);
    }
    data.label = std::move(label);
  }
}

namespace {

/// The points a writer writes: all of them (Keep) or the valid ones (Drop).
struct WrittenPoints {
  std::vector<std::size_t> index;  ///< into the cloud; empty with all = true
  bool all = true;
  std::size_t count = 0;
  bool intensity = false;  ///< some written point has a finite intensity
};

WrittenPoints selectPoints(const OrganizedCloud& cloud, InvalidPoints invalid) {
  WrittenPoints w;
  w.all = invalid == InvalidPoints::Keep;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const CloudPoint& p = cloud.points[i];
    if (!w.all && !isFinite(p)) continue;
    if (!w.all) w.index.push_back(i);
    w.intensity = w.intensity || std::isfinite(p.intensity);
  }
  w.count = w.all ? cloud.size() : w.index.size();
  return w;
}

std::size_t pointAt(const WrittenPoints& w, std::size_t k) { return w.all ? k : w.index[k]; }

/// Shortest text that reads back as the same float ("0.1", "nan").
void appendFloat(std::string& out, float v) {
  if (std::isnan(v)) {
    out += "nan";
    return;
  }
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ec == std::errc() ? r.ptr : buf);
}

void writePly(const std::string& path, const OrganizedCloud& cloud, const std::vector<std::uint32_t>* label,
              const WrittenPoints& w, bool ascii) {
  std::string out = "ply\nformat ";
  out += ascii ? "ascii" : "binary_little_endian";
  out += " 1.0\ncomment written by rangenav\n";
  if (w.all && cloud.rows > 1) {  // pcl::PLYReader reads these back as width x height
    out += "obj_info num_cols " + std::to_string(cloud.cols) + "\n";
    out += "obj_info num_rows " + std::to_string(cloud.rows) + "\n";
  }
  out += "element vertex " + std::to_string(w.count) + "\n";
  out += "property float x\nproperty float y\nproperty float z\n";
  if (w.intensity) out += "property float intensity\n";
  if (label) out += "property uint label\n";
  out += "end_header\n";
  for (std::size_t k = 0; k < w.count; ++k) {
    const std::size_t i = pointAt(w, k);
    const CloudPoint& p = cloud.points[i];
    const float v[4] = {p.x, p.y, p.z, p.intensity};
    const int nv = w.intensity ? 4 : 3;
    if (ascii) {
      for (int j = 0; j < nv; ++j) {
        if (j) out += ' ';
        appendFloat(out, v[j]);
      }
      if (label) out += " " + std::to_string((*label)[i]);
      out += '\n';
    } else {
      out.append(reinterpret_cast<const char*>(v), sizeof(float) * static_cast<std::size_t>(nv));  // x86: little-endian
      if (label) out.append(reinterpret_cast<const char*>(&(*label)[i]), sizeof(std::uint32_t));
    }
  }
  writeFileAtomically(path, out);
}

void writeXyz(const std::string& path, const OrganizedCloud& cloud, const std::vector<std::uint32_t>* label,
              const WrittenPoints& w) {
  std::string out = "// x y z";
  if (w.intensity) out += " intensity";
  if (label) out += " label";
  out += '\n';
  for (std::size_t k = 0; k < w.count; ++k) {
    const std::size_t i = pointAt(w, k);
    const CloudPoint& p = cloud.points[i];
    appendFloat(out, p.x);
    out += ' ';
    appendFloat(out, p.y);
    out += ' ';
    appendFloat(out, p.z);
    if (w.intensity) {
      out += ' ';
      appendFloat(out, p.intensity);
    }
    if (label) out += " " + std::to_string((*label)[i]);
    out += '\n';
  }
  writeFileAtomically(path, out);
}

}  // namespace
}  // namespace io_detail

CloudWriteResult writeCloud(const std::string& path, const OrganizedCloud& cloud, const CloudWriteOptions& options,
                            const std::vector<std::uint32_t>* label) {
  CloudWriteResult r;
  if (options.format) {
    r.format = *options.format;
  } else if (const auto ext = cloudFormatFromExtension(path)) {
    r.format = *ext;
  } else {
    throw InputError(path + ": cannot tell the cloud format without an extension (expected .pcd, .ply, .xyz or .asc)");
  }
  if (cloud.points.size() != static_cast<std::size_t>(cloud.rows) * static_cast<std::size_t>(cloud.cols))
    throw InputError(path + ": cloud has " + std::to_string(cloud.points.size()) + " points, expected rows x cols = " +
                     std::to_string(cloud.rows) + "x" + std::to_string(cloud.cols));
  if (label && label->size() != cloud.size())
    throw InputError(path + ": " + std::to_string(label->size()) + " labels for " + std::to_string(cloud.size()) + " points");
  r.invalid = options.invalid.value_or(defaultInvalidPoints(r.format));
  const io_detail::WrittenPoints w = io_detail::selectPoints(cloud, r.invalid);
  r.points_written = w.count;
  r.invalid_dropped = cloud.size() - w.count;
  r.organized = w.all && cloud.rows > 1;
  switch (r.format) {
    case CloudFormat::Pcd: {
      if (w.all) {
        if (label) writeTruthPcd(path, cloud, *label, options.encoding);
        else writeCloudPcd(path, cloud, options.encoding);
        break;
      }
      if (w.count == 0)
        throw InputError(path + ": no valid point to write (a PCD needs at least one; --invalid nan keeps the invalid ones)");
      OrganizedCloud valid;
      valid.rows = 1;
      valid.cols = static_cast<int>(w.count);
      std::vector<std::uint32_t> valid_label;
      for (std::size_t i : w.index) {
        valid.points.push_back(cloud.points[i]);
        if (label) valid_label.push_back((*label)[i]);
      }
      if (label) writeTruthPcd(path, valid, valid_label, options.encoding);
      else writeCloudPcd(path, valid, options.encoding);
      break;
    }
    case CloudFormat::Ply: io_detail::writePly(path, cloud, label, w, options.encoding == PcdEncoding::Ascii); break;
    case CloudFormat::Xyz: io_detail::writeXyz(path, cloud, label, w); break;
  }
  return r;
}

CloudFileData readCloudFile(const std::string& path, const CloudReadOptions& options) {
  requireRegularFile(path);
  const std::string head = io_detail::readHead(path, io_detail::kMaxPcdHeaderBytes);
  CloudFileData data;
  if (io_detail::looksLikePly(head)) io_detail::readPlyCloud(path, head, options, data);
  else if (io_detail::looksLikePcd(head)) io_detail::readPcdCloud(path, options, data);
  else if (io_detail::looksLikeXyz(head)) io_detail::readXyzCloud(path, options, data);
  else if (head.empty()) throw FormatError(path + ": empty file, expected a PCD, PLY or XYZ cloud");
  else throw FormatError(path + ": unknown cloud format (expected a PCD header, PLY magic 'ply' or XYZ text lines)");
  return data;
}

OrganizedCloud readCloud(const std::string& path) { return std::move(readCloudFile(path).cloud); }

FileProbe probeFile(const std::string& path) {
  requireRegularFile(path);
  const std::string head = io_detail::readHead(path, io_detail::kMaxPcdHeaderBytes + 4096);
  FileProbe p;
  if (head.empty()) throw FormatError(path + ": empty file, unknown format (expected USF, PGM, PCD, PLY or XYZ)");
  if (head.size() >= 3 && head[0] == 'P' && head[1] == '5' && std::isspace(static_cast<unsigned char>(head[2]))) {
    p.kind = FileProbe::Kind::RangeImage;
    p.format = "pgm";
  } else if (head.rfind("rows:", 0) == 0) {
    p.kind = FileProbe::Kind::RangeImage;
    p.format = "usf";
  } else if (io_detail::looksLikePcd(head)) {
    const io_detail::PcdHeader h = io_detail::parsePcdHeader(head, path);
    p.format = "pcd";
    p.encoding = toString(h.encoding);
    for (const auto& f : h.fields) p.fields.push_back(f.name);
    if (h.find("range")) p.kind = FileProbe::Kind::RangeImage;
    else if (h.find("x") && h.find("y") && h.find("z")) p.kind = FileProbe::Kind::Cloud;
    else
      throw FormatError(path + ": PCD has neither a 'range' field (range image) nor x, y, z (cloud); fields: " +
                        h.fieldList());
  } else if (io_detail::looksLikePly(head)) {
    const io_detail::PlyHeader h = io_detail::parsePlyHeader(head, path);
    p.format = "ply";
    p.encoding = h.format;
    p.fields = h.vertex;
  } else if (io_detail::looksLikeXyz(head)) {
    p.format = "xyz";
    p.encoding = "text";
  } else {
    throw FormatError(path + ": unknown format (expected a USF header 'rows:', PGM magic 'P5', a PCD header, PLY "
                             "magic 'ply' or XYZ text lines)");
  }
  return p;
}

}  // namespace rangenav
