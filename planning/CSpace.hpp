#pragma once
/// \file CSpace.hpp
/// The configuration space of a disc robot with a range camera (paper §3.1, docs/camera-model.md §6):
/// every cell of a Grid2D is classified as Collision, PhysicalSafe, VisionSafe or Unknown.
///
/// Conventions (all distances between cell centres, cells treated as their centre points):
/// - clearance: exact Euclidean distance transform of the Occupied cells (Felzenszwalb-Huttenlocher,
///   separable, exact), clamped to `clearance_cap_m`.
/// - the robot disc (open, radius ρ) overlaps a cell when that cell's centre is nearer than ρ.
/// - planning (Fig. 5 b, c): a configuration is plannable when its centre is not Occupied and no
///   Occupied cell is nearer than ρ. Unknown cells are allowed.
/// - path following: a plannable configuration whose disc overlaps an Unknown cell is a collision.
/// - vision safe: physical safe for following, and no Unknown cell within R_blind (distance <= R)
///   is directly visible from the centre.
/// - line rule (visibility): the supercover of the segment between the two cell centres, i.e.
///   every cell whose closed square touches the segment (a segment through a lattice corner
///   touches all four cells there, so grazing an obstacle's corner blocks the view). A target is
///   directly visible when every cell of the supercover other than the two ends is Empty: the
///   sensor images the first non-Empty cell along the line, so an Unknown cell is seen only
///   through Empty cells, and Unknown cells hidden behind obstacles (or behind nearer Unknown
///   cells) do not count. Consequence used for speed: the cell before a directly visible Unknown
///   cell on the line is Empty (or the robot's own, Empty, cell) and touches it, so the Unknown
///   cell is a frontier cell (an Unknown cell with an Empty 8-neighbour); only frontier cells
///   within R_blind need a line test. Visibility is symmetric.
/// - cells outside the grid are neither obstacles nor unknown (give maps a border if that matters).
///
/// Cost: three linear passes (two exact EDTs, a bounded 4-connected search from the frontier
/// through Empty cells) plus line tests for the cells within R_blind of a frontier. The search
/// bounds the tests: a visible frontier cell is joined to the centre by an Empty staircase of
/// |dx| + |dy| steps, so frontier cells nearer (in |dx| + |dy|) than the search distance, and all
/// frontier cells of centres farther than sqrt(2) R_blind, are skipped without changing the result.
/// A line test reads the non-Empty cells as bits (row-major and transposed), a run of up to 56
/// cells along the line's major axis per 64-bit load; each frontier cell remembers the cell that
/// blocked its last line, and the next robot cell first checks that one (exact square/segment
/// test). The candidate filter and the clamped transforms have an AVX2 kernel (CSpaceKernel).
#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "mapping/Grid2D.hpp"
#include "mapping/MapIO.hpp"

namespace rangenav {

/// The four levels of the safe map (Fig. 7).
enum class ConfigClass : std::uint8_t {
  Collision = 0,     ///< overlaps an Occupied cell, or (path following) an Unknown cell
  PhysicalSafe = 1,  ///< collides with nothing in any orientation, but not vision safe
  VisionSafe = 2,    ///< physical safe and no visible Unknown cell within R_blind
  Unknown = 3        ///< the centre cell itself is Unknown
};

const char* toString(ConfigClass c);

/// The classification kernels: the clamped distance transforms and the visibility candidate
/// filter are plain C++ (Scalar, the x86-64 baseline the compiler vectorises with SSE2) or AVX2
/// (function target attributes, chosen at run time). Auto picks AVX2 where the CPU has it. The
/// result is the same with every kernel.
enum class CSpaceKernel : std::uint8_t { Auto = 0, Scalar = 1, Avx2 = 2 };
/// "auto", "scalar", "avx2".
const char* toString(CSpaceKernel k);
/// Whether this CPU and build can run the kernel (Auto and Scalar: always).
bool cspaceKernelSupported(CSpaceKernel k);
/// The kernel Auto resolves to on this CPU.
CSpaceKernel cspaceKernelAuto();

struct CSpaceConfig {
  double robot_radius_m = 0.3;   ///< [m] ρ, radius of the robot disc
  double blind_radius_m = 1.5;   ///< [m] R_blind, sensor footprint radius (nearest imageable distance)
  double clearance_cap_m = 2.0;  ///< [m] clearance is exact below this and clamped to it; bounds
                                 ///< the window an incremental update recomputes
  CSpaceKernel kernel = CSpaceKernel::Auto;  ///< a kernel other than Auto that the CPU lacks: ConfigError
};

/// Inclusive rectangle of cells.
struct CellBox {
  int col_min = 0;
  int row_min = 0;
  int col_max = -1;
  int row_max = -1;
  bool empty() const { return col_max < col_min || row_max < row_min; }
};

/// Widest and tallest grid classifyCSpace takes [cells] (its kernels index a row with 16 bits).
constexpr int kMaxCSpaceSideCells = 32767;

struct CSpace {
  CSpaceConfig config;
  int width = 0;                                        ///< columns
  int height = 0;                                       ///< rows
  double resolution_m = 0.05;                           ///< [m] cell size
  Eigen::Vector2d origin_m = Eigen::Vector2d::Zero();   ///< [m] lower-left corner of cell (0,0)
  std::vector<ConfigClass> classes;                     ///< width*height, row-major
  std::vector<float> clearance_m;        ///< [m] distance to the nearest Occupied cell, <= clearance_cap_m
  std::vector<std::uint8_t> overlaps_unknown;  ///< 1: the disc overlaps an Unknown cell (its own centre included)
  std::vector<std::uint8_t> plannable;   ///< 1: non-collision configuration for planning

  std::size_t index(int col, int row) const { return static_cast<std::size_t>(row) * width + col; }
  bool inside(int col, int row) const { return col >= 0 && row >= 0 && col < width && row < height; }
  ConfigClass at(int col, int row) const { return classes[index(col, row)]; }
  bool visionSafe(int col, int row) const { return at(col, row) == ConfigClass::VisionSafe; }
  /// Non-collision for path following: plannable and the disc overlaps no Unknown cell.
  bool followable(int col, int row) const {
    const std::size_t i = index(col, row);
    return plannable[i] && !overlaps_unknown[i];
  }
};

/// Classifies every cell of `grid`. Throws ConfigError on a non-positive radius, cap < radius,
/// R_blind or the cap wider than 200 cells, an empty grid, a grid wider or taller than
/// kMaxCSpaceSideCells, or a kernel the CPU lacks. Scratch
/// memory (about 40 bytes per cell of the largest grid seen) is kept per thread for the next call.
CSpace classifyCSpace(const Grid2D& grid, const CSpaceConfig& config);

/// Recomputes `cspace` after the cells in `changed` (inclusive box) of `grid` changed; `grid` is
/// the whole new grid (same size as before). Only cells within max(R_blind + 1, ρ, cap) + 1 cells
/// of the box are reclassified, reading the grid within that margin again; the result equals
/// classifyCSpace(grid, cspace.config).
void updateCSpace(CSpace& cspace, const Grid2D& grid, const CellBox& changed);
/// Same with a list of changed cells (col, row); their bounding box is recomputed.
void updateCSpace(CSpace& cspace, const Grid2D& grid, const std::vector<Eigen::Vector2i>& changed);

/// The window (inclusive) updateCSpace reclassifies for a change in `changed`, clipped to the grid.
CellBox affectedBox(const CSpace& cspace, const CellBox& changed);

/// Calls visit(col, row) for each cell of the supercover line from `a` to `b` (the rule above),
/// in order from a to b inclusive; where the segment passes exactly through a lattice corner both
/// side cells are visited before the diagonal one. Stops early when visit returns false; returns
/// false if it stopped early. The set of cells is the same from b to a.
template <typename Visit>
bool forEachLineCell(Eigen::Vector2i a, Eigen::Vector2i b, Visit&& visit) {
  const int dx = b.x() - a.x(), dy = b.y() - a.y();
  const long long nx = dx < 0 ? -dx : dx, ny = dy < 0 ? -dy : dy;
  const int sx = dx < 0 ? -1 : 1, sy = dy < 0 ? -1 : 1;
  int x = a.x(), y = a.y();
  if (!visit(x, y)) return false;
  for (long long ix = 0, iy = 0; ix < nx || iy < ny;) {
    // Which grid line does the segment cross next: x = ix + 1/2 (d < 0) or y = iy + 1/2 (d > 0)?
    const long long d = (1 + 2 * ix) * ny - (1 + 2 * iy) * nx;
    if (d == 0) {  // through a lattice corner: both side cells touch the segment
      if (!visit(x + sx, y) || !visit(x, y + sy)) return false;
      x += sx;
      y += sy;
      ++ix;
      ++iy;
    } else if (d < 0) {
      x += sx;
      ++ix;
    } else {
      y += sy;
      ++iy;
    }
    if (!visit(x, y)) return false;
  }
  return true;
}

/// True when every cell strictly between `from` and `to` on the line rule above is Empty. Both
/// cells must be inside the grid.
bool directlyVisible(const Grid2D& grid, Eigen::Vector2i from, Eigen::Vector2i to);

/// Grey levels of the safe map image: Collision 0, Unknown 96, PhysicalSafe 176, VisionSafe 255.
std::uint8_t safeMapGrey(ConfigClass c);
/// The safe map as a greyscale image (rows top-down, i.e. highest y first).
PgmImage safeMapImage(const CSpace& cspace);
/// The one safe-map palette (the `.ppm` safe map and viz::renderSafeMap): Collision red
/// (200, 30, 30), PhysicalSafe yellow (230, 200, 40), VisionSafe green (40, 170, 60), Unknown grey
/// (128, 128, 128); RGB, 8 bits each.
std::array<std::uint8_t, 3> safeMapColour(ConfigClass c);
/// Writes the safe map atomically: `.pgm` (grey levels above) or `.ppm` (safeMapColour).
/// Other extensions: InputError.
void writeSafeMap(const std::string& path, const CSpace& cspace);

}  // namespace rangenav
