/// \file RangeIO.cpp
/// Format detection and dispatch for range images.
#include "io/RangeIO.hpp"

#include <cctype>
#include <fstream>

#include "core/Paths.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "io/Detail.hpp"

namespace rangenav {

std::string toString(RangeFormat f) {
  switch (f) {
    case RangeFormat::Usf: return "usf";
    case RangeFormat::Pcd: return "pcd";
    case RangeFormat::Pgm: return "pgm";
  }
  return "?";
}

RangeFormat detectRangeFormat(const std::string& path) {
  requireRegularFile(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open for reading");
  std::string head(4096, '\0');
  in.read(&head[0], static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  if (head.empty()) throw FormatError(path + ": empty file, unknown format (expected USF, PCD or PGM)");
  if (head.size() >= 3 && head[0] == 'P' && head[1] == '5' && std::isspace(static_cast<unsigned char>(head[2])))
    return RangeFormat::Pgm;
  if (head.rfind("rows:", 0) == 0) return RangeFormat::Usf;
  if (io_detail::looksLikePcd(head)) return RangeFormat::Pcd;
  throw FormatError(path + ": unknown format (expected a USF header 'rows:', a PCD header or PGM magic 'P5')");
}

RangeFormat rangeFormatFromExtension(const std::string& path) {
  const std::string ext = io_detail::lower(extensionOf(path));
  if (ext == ".range" || ext == ".usf") return RangeFormat::Usf;
  if (ext == ".pcd") return RangeFormat::Pcd;
  if (ext == ".pgm") return RangeFormat::Pgm;
  throw InputError(path + ": cannot tell the range image format from the extension '" + ext +
                   "' (expected .range, .usf, .pcd or .pgm)");
}

RangeImage readRangeImage(const std::string& path, const RangeReadOptions& options) {
  switch (detectRangeFormat(path)) {
    case RangeFormat::Usf: return readUsf(path, options);
    case RangeFormat::Pcd: return readRangePcd(path, options);
    case RangeFormat::Pgm: return readPgm(path, options);
  }
  throw FormatError(path + ": unknown format");
}

void writeRangeImage(const std::string& path, const RangeImage& image, const RangeWriteOptions& options) {
  switch (rangeFormatFromExtension(path)) {
    case RangeFormat::Usf: writeUsf(path, image, options); return;
    case RangeFormat::Pcd: writeRangePcd(path, image, options); return;
    case RangeFormat::Pgm: writePgm(path, image, options); return;
  }
}

}  // namespace rangenav
