#pragma once
/// \file MapIO.hpp
/// Readers and writers for 2-D maps: ROS map_server maps (a YAML file naming a PGM image) and
/// MovingAI benchmark maps (`.map`). Both formats store image rows top-down; Grid2D has row 0 at
/// the lowest y, so every reader and writer here flips the rows.
///
/// Errors: a malformed YAML file or a bad key is a ConfigError naming the file, line and key; a
/// malformed image or `.map` file is a FormatError naming the file and the line (or byte offset).
#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "mapping/Grid2D.hpp"

namespace rangenav {

// ---------------------------------------------------------------------------------------------
// PGM images (netpbm greyscale, 8 bit)
// ---------------------------------------------------------------------------------------------

/// An 8-bit greyscale image as stored in a PGM file: rows top-down, `pixels` row-major.
struct PgmImage {
  int width = 0;                     ///< [pixels]
  int height = 0;                    ///< [pixels]
  int maxval = 255;                  ///< largest grey value the file may hold (1..255)
  std::vector<std::uint8_t> pixels;  ///< width*height grey values, first row = top of the image
};

/// Reads a PGM file, binary (`P5`) or ASCII (`P2`), maxval 1..255, `#` comments in the header.
/// Throws FormatError naming the file and the line (header, P2 data) or byte offset (P5 data).
PgmImage readPgm(const std::string& path);
/// Parses PGM bytes; `where` names their origin in errors.
PgmImage parsePgm(const std::string& bytes, const std::string& where);
/// Encodes a PGM image, binary P5 (`ascii` false) or P2.
std::string encodePgm(const PgmImage& image, bool ascii = false);
/// Encodes an 8-bit RGB image (PPM P6); `rgb` holds width*height*3 bytes, rows top-down.
std::string encodePpm(int width, int height, const std::vector<std::uint8_t>& rgb);

// ---------------------------------------------------------------------------------------------
// ROS map_server maps
// ---------------------------------------------------------------------------------------------

/// How map_server turns grey values into occupancy (its `mode` key).
enum class RosMapMode {
  Trinary,  ///< p > occupied_thresh: occupied; p < free_thresh: free; otherwise unknown
  Scale,    ///< as trinary (Grid2D holds no probabilities, so in-between values become unknown)
  Raw       ///< the grey value is the occupancy in percent: 0..100 compared with the thresholds
            ///< as value/100; values above 100 (e.g. 255, map_server's -1) are unknown
};

/// The keys of a map_server YAML file, units converted.
struct RosMapMeta {
  std::string image;                ///< image file name as written in the YAML (relative to it)
  double resolution_m = 0.05;       ///< [m] cell size
  Eigen::Vector2d origin_m = Eigen::Vector2d::Zero();  ///< [m] lower-left corner of the map
  double origin_yaw_rad = 0.0;      ///< [rad] map rotation (kept, not applied to Grid2D)
  double occupied_thresh = 0.65;    ///< occupancy probability above which a cell is occupied
  double free_thresh = 0.196;       ///< occupancy probability below which a cell is free
  bool negate = false;              ///< white = occupied when true
  RosMapMode mode = RosMapMode::Trinary;
};

struct RosMap {
  Grid2D grid;
  RosMapMeta meta;
};

/// Reads a map_server YAML file and the PGM image it names (relative paths resolved against the
/// YAML file's folder). Probability p = (255 - v)/255 for a grey value v scaled to 0..255
/// (p = v/255 when negate), as map_server computes it.
RosMap readRosMap(const std::string& yaml_path);

/// Writes `grid` as `<yaml_path>` plus an image beside it (`image_name`, default: the YAML file's
/// stem + ".pgm"), trinary, as map_saver does: occupied 0, free 254, unknown 205,
/// occupied_thresh 0.65, free_thresh 0.196. Both files are written atomically. `image_path`,
/// when given, is where the image bytes go instead (a staged temporary of the image the YAML
/// names), so that a caller staging its outputs never touches the final image before commit.
void writeRosMap(const std::string& yaml_path, const Grid2D& grid, double origin_yaw_rad = 0.0,
                 const std::string& image_name = "", bool ascii_pgm = false, const std::string& image_path = "");

/// Converts an image (rows top-down) to a grid with the given meta data.
Grid2D gridFromPgm(const PgmImage& image, const RosMapMeta& meta);
/// The trinary image map_saver would write for `grid` (rows top-down).
PgmImage pgmFromGrid(const Grid2D& grid);

// ---------------------------------------------------------------------------------------------
// MovingAI benchmark maps
// ---------------------------------------------------------------------------------------------

/// Reads a MovingAI `.map` file: `type <name>`, `height H`, `width W`, `map`, then H rows of W
/// characters, top-down. `.`, `G` and `S` are passable (Empty); any other character is blocked
/// (Occupied). The grid's origin is (0, 0); `cell_m` [m] is the cell size.
Grid2D readMovingAiMap(const std::string& path, double cell_m);
/// Parses `.map` text; `where` names its origin in errors.
Grid2D parseMovingAiMap(const std::string& text, const std::string& where, double cell_m);
/// Writes `grid` as a `.map` file (`type octile`): Empty '.', Occupied '@', Unknown `unknown_char`
/// (MovingAI maps know no unknown; any character but . G S reads back as blocked).
void writeMovingAiMap(const std::string& path, const Grid2D& grid, char unknown_char = '@');

/// Grid2D cell (col, row) of the MovingAI cell (x = column, y = row counted from the top) in a
/// map of `height` rows.
inline Eigen::Vector2i movingAiToGrid(int x, int y, int height) { return {x, height - 1 - y}; }
/// MovingAI cell (x, y from the top) of a Grid2D cell (col, row from the bottom).
inline Eigen::Vector2i gridToMovingAi(int col, int row, int height) { return {col, height - 1 - row}; }

}  // namespace rangenav
