#pragma once
/// \file Grid2D.hpp
/// A 2-D occupancy grid with three states. Cell (col, row) covers
/// [origin.x + col*res, origin.x + (col+1)*res) x [origin.y + row*res, origin.y + (row+1)*res)
/// in the world frame (x, y on the ground, z up); row 0 is the lowest y (as in ROS map_server
/// after it flips the image; MovingAI readers flip their top-down rows accordingly).
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <vector>

namespace rangenav {

enum class Cell : std::uint8_t { Unknown = 0, Empty = 1, Occupied = 2 };

struct Grid2D {
  int width = 0;                                   ///< columns
  int height = 0;                                  ///< rows
  double resolution_m = 0.05;                      ///< [m] cell size
  Eigen::Vector2d origin_m = Eigen::Vector2d::Zero();  ///< [m] world position of cell (0,0)'s lower-left corner
  std::vector<Cell> cells;                         ///< width*height, row-major

  Grid2D() = default;
  Grid2D(int w, int h, double res, Cell fill = Cell::Unknown)
      : width(w), height(h), resolution_m(res), cells(static_cast<std::size_t>(w) * h, fill) {}

  bool inside(int col, int row) const { return col >= 0 && row >= 0 && col < width && row < height; }
  std::size_t index(int col, int row) const { return static_cast<std::size_t>(row) * width + col; }
  Cell at(int col, int row) const { return cells[index(col, row)]; }
  Cell& at(int col, int row) { return cells[index(col, row)]; }
  /// World coordinates [m] of a cell centre.
  Eigen::Vector2d cellCentre(int col, int row) const {
    return origin_m + resolution_m * Eigen::Vector2d(col + 0.5, row + 0.5);
  }
  /// Cell containing a world point (may be outside the grid).
  Eigen::Vector2i cellOf(const Eigen::Vector2d& p_m) const {
    const Eigen::Vector2d q = (p_m - origin_m) / resolution_m;
    return Eigen::Vector2i(static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())));
  }
};

}  // namespace rangenav
