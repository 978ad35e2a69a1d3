#include "mapping/MapIO.hpp"

#include <cctype>
#include <cmath>
#include <sstream>

#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Format.hpp"
#include "core/Paths.hpp"
#include "core/Limits.hpp"
#include "core/Yaml.hpp"

namespace rangenav {

namespace {

/// readFile() with its InputError turned into a FormatError (the file is a data file).
std::string readDataFile(const std::string& path, const std::string& context) {
  try {
    return readFile(path);
  } catch (const IoError&) {
    throw;
  } catch (const InputError& e) {
    throw FormatError(context + e.what());
  }
}

/// Cursor over PGM bytes that tracks the line number for error messages.
class PgmCursor {
public:
  PgmCursor(const std::string& bytes, const std::string& where) : s_(bytes), where_(where) {}

  /// Skips whitespace and `#` comments.
  void skipSpace() {
    while (pos_ < s_.size()) {
      const char c = s_[pos_];
      if (c == '#') {
        while (pos_ < s_.size() && s_[pos_] != '\n') ++pos_;
      } else if (std::isspace(static_cast<unsigned char>(c))) {
        if (c == '\n') ++line_;
        ++pos_;
      } else {
        return;
      }
    }
  }

  /// Reads a non-negative decimal integer token; `what` names it in errors.
  long readUnsigned(const char* what) {
    skipSpace();
    if (pos_ >= s_.size()) throw FormatError(place() + ": unexpected end of file, expected " + what);
    const std::size_t start = pos_;
    long v = 0;
    while (pos_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[pos_]))) {
      v = v * 10 + (s_[pos_] - '0');
      if (v > 100000000L) throw FormatError(place() + ": " + what + " is too large");
      ++pos_;
    }
    if (pos_ == start || (pos_ < s_.size() && !std::isspace(static_cast<unsigned char>(s_[pos_])) && s_[pos_] != '#')) {
      std::size_t end = start;
      while (end < s_.size() && !std::isspace(static_cast<unsigned char>(s_[end]))) ++end;
      throw FormatError(place() + ": expected " + what + " (a non-negative integer), got '" +
                        s_.substr(start, std::min<std::size_t>(end - start, 20)) + "'");
    }
    return v;
  }

  std::string place() const { return where_ + ":" + std::to_string(line_); }
  std::size_t pos() const { return pos_; }
  void advance(std::size_t n) { pos_ += n; }
  const std::string& bytes() const { return s_; }
  int line() const { return line_; }
  void newline() { ++line_; }

private:
  const std::string& s_;
  const std::string& where_;
  std::size_t pos_ = 0;
  int line_ = 1;
};

std::string trimRight(std::string s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
  return s;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// PGM
// ---------------------------------------------------------------------------------------------

PgmImage parsePgm(const std::string& bytes, const std::string& where) {
  PgmCursor cur(bytes, where);
  if (bytes.size() < 2 || bytes[0] != 'P' || (bytes[1] != '5' && bytes[1] != '2'))
    throw FormatError(where + ":1: expected a PGM magic number 'P5' or 'P2'");
  const bool ascii = bytes[1] == '2';
  cur.advance(2);
  if (cur.pos() < bytes.size() && !std::isspace(static_cast<unsigned char>(bytes[cur.pos()])) && bytes[cur.pos()] != '#')
    throw FormatError(where + ":1: expected whitespace after the magic number");
  PgmImage img;
  const long w = cur.readUnsigned("the image width");
  const long h = cur.readUnsigned("the image height");
  const long maxval = cur.readUnsigned("the maximum grey value");
  if (w <= 0 || h <= 0) throw FormatError(cur.place() + ": image size must be positive, got " + std::to_string(w) + " x " + std::to_string(h));
  checkGridCells(static_cast<double>(w), static_cast<double>(h), cur.place() + ": PGM width x height");
  if (maxval < 1 || maxval > 255)
    throw FormatError(cur.place() + ": expected a maximum grey value 1..255 (8-bit PGM), got " + std::to_string(maxval));
  img.width = static_cast<int>(w);
  img.height = static_cast<int>(h);
  img.maxval = static_cast<int>(maxval);
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  img.pixels.resize(n);
  if (!ascii) {
    // Exactly one whitespace byte separates the header from the raster.
    if (cur.pos() >= bytes.size()) throw FormatError(cur.place() + ": missing pixel data");
    cur.advance(1);
    const std::size_t start = cur.pos();
    if (bytes.size() - start < n)
      throw FormatError(where + ": byte offset " + std::to_string(bytes.size()) + ": pixel data ends early, expected " +
                        std::to_string(n) + " bytes from offset " + std::to_string(start) + ", found " +
                        std::to_string(bytes.size() - start));
    for (std::size_t i = 0; i < n; ++i) {
      const auto v = static_cast<std::uint8_t>(bytes[start + i]);
      if (v > maxval)
        throw FormatError(where + ": byte offset " + std::to_string(start + i) + ": grey value " + std::to_string(v) +
                          " exceeds maxval " + std::to_string(maxval));
      img.pixels[i] = v;
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const long v = cur.readUnsigned("a grey value");
      if (v > maxval)
        throw FormatError(cur.place() + ": grey value " + std::to_string(v) + " exceeds maxval " + std::to_string(maxval));
      img.pixels[i] = static_cast<std::uint8_t>(v);
    }
    cur.skipSpace();
    if (cur.pos() != bytes.size())
      throw FormatError(cur.place() + ": unexpected data after " + std::to_string(n) + " grey values");
  }
  return img;
}

PgmImage readPgm(const std::string& path) { return parsePgm(readDataFile(path, ""), path); }

std::string encodePgm(const PgmImage& image, bool ascii) {
  if (image.width <= 0 || image.height <= 0 ||
      image.pixels.size() != static_cast<std::size_t>(image.width) * image.height || image.maxval < 1 || image.maxval > 255)
    throw InputError("encodePgm: image size and pixel count disagree or maxval outside 1..255");
  std::ostringstream out;
  out << (ascii ? "P2\n" : "P5\n") << image.width << ' ' << image.height << '\n' << image.maxval << '\n';
  if (!ascii) {
    out.write(reinterpret_cast<const char*>(image.pixels.data()), static_cast<std::streamsize>(image.pixels.size()));
  } else {
    for (int r = 0; r < image.height; ++r) {
      for (int c = 0; c < image.width; ++c)
        out << (c ? " " : "") << static_cast<int>(image.pixels[static_cast<std::size_t>(r) * image.width + c]);
      out << '\n';
    }
  }
  return out.str();
}

std::string encodePpm(int width, int height, const std::vector<std::uint8_t>& rgb) {
  if (width <= 0 || height <= 0 || rgb.size() != static_cast<std::size_t>(width) * height * 3)
    throw InputError("encodePpm: image size and pixel count disagree");
  std::string out = "P6\n" + std::to_string(width) + " " + std::to_string(height) + "\n255\n";
  out.append(reinterpret_cast<const char*>(rgb.data()), rgb.size());
  return out;
}

// ---------------------------------------------------------------------------------------------
// ROS map_server
// ---------------------------------------------------------------------------------------------

Grid2D gridFromPgm(const PgmImage& image, const RosMapMeta& meta) {
  Grid2D g(image.width, image.height, meta.resolution_m, Cell::Unknown);
  g.origin_m = meta.origin_m;
  for (int r = 0; r < image.height; ++r) {
    const int row = image.height - 1 - r;  // image top row = highest y
    for (int c = 0; c < image.width; ++c) {
      const int raw = image.pixels[static_cast<std::size_t>(r) * image.width + c];
      Cell cell = Cell::Unknown;
      if (meta.mode == RosMapMode::Raw) {
        if (raw <= 100) {
          const double p = raw / 100.0;
          cell = p > meta.occupied_thresh ? Cell::Occupied : (p < meta.free_thresh ? Cell::Empty : Cell::Unknown);
        }
      } else {
        const double v = image.maxval == 255 ? raw : std::round(raw * 255.0 / image.maxval);
        const double p = meta.negate ? v / 255.0 : (255.0 - v) / 255.0;
        cell = p > meta.occupied_thresh ? Cell::Occupied : (p < meta.free_thresh ? Cell::Empty : Cell::Unknown);
      }
      g.at(c, row) = cell;
    }
  }
  return g;
}

PgmImage pgmFromGrid(const Grid2D& grid) {
  PgmImage img;
  img.width = grid.width;
  img.height = grid.height;
  img.maxval = 255;
  img.pixels.resize(static_cast<std::size_t>(grid.width) * grid.height);
  for (int row = 0; row < grid.height; ++row) {
    const int r = grid.height - 1 - row;
    for (int c = 0; c < grid.width; ++c) {
      const Cell cell = grid.at(c, row);
      img.pixels[static_cast<std::size_t>(r) * grid.width + c] =
          cell == Cell::Occupied ? 0 : (cell == Cell::Empty ? 254 : 205);
    }
  }
  return img;
}

RosMap readRosMap(const std::string& yaml_path) {
  YAML::Node root;
  try {
    root = loadYamlFile(yaml_path);
  } catch (const ConfigError&) {
    throw;
  } catch (const InputError& e) {
    throw ConfigError(e.what());
  }
  const YamlMap map(root, yaml_path);
  RosMap out;
  RosMapMeta& meta = out.meta;
  meta.image = map.getString("image");
  if (meta.image.empty()) throw ConfigError(map.place("image") + ": expected an image file name");
  meta.resolution_m = map.getDouble("resolution");
  if (!(meta.resolution_m > 0.0)) throw ConfigError(map.place("resolution") + ": expected a positive cell size [m]");
  const auto origin = map.getVec3("origin");
  meta.origin_m = Eigen::Vector2d(origin[0], origin[1]);
  meta.origin_yaw_rad = origin[2];
  meta.occupied_thresh = map.getDouble("occupied_thresh");
  meta.free_thresh = map.getDouble("free_thresh");
  if (!(meta.occupied_thresh >= 0.0 && meta.occupied_thresh <= 1.0))
    throw ConfigError(map.place("occupied_thresh") + ": expected a probability in [0, 1]");
  if (!(meta.free_thresh >= 0.0 && meta.free_thresh <= meta.occupied_thresh))
    throw ConfigError(map.place("free_thresh") + ": expected a probability in [0, occupied_thresh]");
  // map_server writes `negate: 0`; accept 0/1 and true/false.
  if (map.has("negate")) {
    const YAML::Node n = map.getNode("negate");
    const std::string s = n.IsScalar() ? n.Scalar() : std::string();
    if (s == "0" || s == "false") meta.negate = false;
    else if (s == "1" || s == "true") meta.negate = true;
    else throw ConfigError(map.place("negate") + ": expected 0 or 1, got '" + s + "'");
  } else {
    throw ConfigError(yamlPlace(yaml_path, root) + ": missing key 'negate'");
  }
  const std::string mode = map.getString("mode", "trinary");
  if (mode == "trinary") meta.mode = RosMapMode::Trinary;
  else if (mode == "scale") meta.mode = RosMapMode::Scale;
  else if (mode == "raw") meta.mode = RosMapMode::Raw;
  else throw ConfigError(map.place("mode") + ": expected trinary, scale or raw, got '" + mode + "'");
  map.finish();

  const std::string image_path = resolveBeside(yaml_path, meta.image);
  const PgmImage img = parsePgm(readDataFile(image_path, map.place("image") + ": image "), image_path);
  out.grid = gridFromPgm(img, meta);
  return out;
}

void writeRosMap(const std::string& yaml_path, const Grid2D& grid, double origin_yaw_rad, const std::string& image_name,
                 bool ascii_pgm, const std::string& image_path_override) {
  if (grid.width <= 0 || grid.height <= 0 || grid.cells.size() != static_cast<std::size_t>(grid.width) * grid.height)
    throw InputError(yaml_path + ": cannot write an empty or inconsistent grid");
  const std::string name = image_name.empty() ? stemOf(yaml_path) + ".pgm" : image_name;
  const std::string image_path =
      !image_path_override.empty() ? image_path_override : resolveBeside(yaml_path, name);
  writeFileAtomically(image_path, encodePgm(pgmFromGrid(grid), ascii_pgm));
  std::ostringstream y;  // shortest text that reads back exactly: resolution: 0.1
  y << "image: " << name << "\n"
    << "resolution: " << formatNumber(grid.resolution_m) << "\n"
    << "origin: [" << formatNumber(grid.origin_m.x()) << ", " << formatNumber(grid.origin_m.y()) << ", "
    << formatNumber(origin_yaw_rad) << "]\n"
    << "negate: 0\n"
    << "occupied_thresh: 0.65\n"
    << "free_thresh: 0.196\n"
    << "mode: trinary\n";
  writeFileAtomically(yaml_path, y.str());
}

// ---------------------------------------------------------------------------------------------
// MovingAI
// ---------------------------------------------------------------------------------------------

Grid2D parseMovingAiMap(const std::string& text, const std::string& where, double cell_m) {
  if (!(cell_m > 0.0) || !std::isfinite(cell_m)) throw InputError(where + ": cell size must be positive [m]");
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  auto next = [&](const char* expected) {
    if (!std::getline(in, line)) throw FormatError(where + ":" + std::to_string(lineno + 1) + ": unexpected end of file, expected " + expected);
    ++lineno;
    line = trimRight(line);
  };
  auto headerInt = [&](const std::string& key) {
    next(("'" + key + " <N>'").c_str());
    std::istringstream ls(line);
    std::string k, extra;
    long v = 0;
    if (!(ls >> k) || k != key)
      throw FormatError(where + ":" + std::to_string(lineno) + ": expected '" + key + " <N>', got '" + line + "'");
    if (!(ls >> v) || (ls >> extra) || v <= 0 || v > 100000)
      throw FormatError(where + ":" + std::to_string(lineno) + ": expected a positive integer after '" + key + "', got '" + line + "'");
    return static_cast<int>(v);
  };
  next("'type <name>'");
  {
    std::istringstream ls(line);
    std::string k, t, extra;
    if (!(ls >> k >> t) || k != "type" || (ls >> extra))
      throw FormatError(where + ":" + std::to_string(lineno) + ": expected 'type <name>', got '" + line + "'");
  }
  const int height = headerInt("height");
  const int width = headerInt("width");
  checkGridCells(width, height, where + ":" + std::to_string(lineno - 1) + "-" + std::to_string(lineno) + ": MovingAI width x height");
  next("'map'");
  if (line != "map") throw FormatError(where + ":" + std::to_string(lineno) + ": expected 'map', got '" + line + "'");
  Grid2D g(width, height, cell_m, Cell::Occupied);
  for (int y = 0; y < height; ++y) {
    next(("row " + std::to_string(y + 1) + " of " + std::to_string(height)).c_str());
    if (static_cast<int>(line.size()) != width)
      throw FormatError(where + ":" + std::to_string(lineno) + ": map row " + std::to_string(y + 1) + " has " +
                        std::to_string(line.size()) + " characters, expected " + std::to_string(width));
    const int row = height - 1 - y;
    for (int x = 0; x < width; ++x) {
      const char c = line[static_cast<std::size_t>(x)];
      g.at(x, row) = (c == '.' || c == 'G' || c == 'S') ? Cell::Empty : Cell::Occupied;
    }
  }
  while (std::getline(in, line)) {
    ++lineno;
    if (!trimRight(line).empty())
      throw FormatError(where + ":" + std::to_string(lineno) + ": unexpected text after " + std::to_string(height) + " map rows");
  }
  return g;
}

Grid2D readMovingAiMap(const std::string& path, double cell_m) {
  return parseMovingAiMap(readDataFile(path, ""), path, cell_m);
}

void writeMovingAiMap(const std::string& path, const Grid2D& grid, char unknown_char) {
  if (grid.width <= 0 || grid.height <= 0 || grid.cells.size() != static_cast<std::size_t>(grid.width) * grid.height)
    throw InputError(path + ": cannot write an empty or inconsistent grid");
  std::string out = "type octile\nheight " + std::to_string(grid.height) + "\nwidth " + std::to_string(grid.width) + "\nmap\n";
  for (int y = 0; y < grid.height; ++y) {
    const int row = grid.height - 1 - y;
    for (int x = 0; x < grid.width; ++x) {
      const Cell c = grid.at(x, row);
      out += c == Cell::Empty ? '.' : (c == Cell::Occupied ? '@' : unknown_char);
    }
    out += '\n';
  }
  writeFileAtomically(path, out);
}

}  // namespace rangenav
