#pragma once
/// Helpers shared by the planning tests: hand-drawn grids and seeded random grids, and an
/// independent supercover test by exact integer geometry.
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "mapping/Grid2D.hpp"
#include "planning/CSpace.hpp"

namespace rangenav::test {

/// Parses a drawing, first line = top row (highest y). '#' Occupied, '?' Unknown, '.' Empty; any
/// other character is an Empty cell whose position is returned in `marks`.
inline Grid2D drawGrid(const std::vector<std::string>& lines, double res,
                       std::map<char, Eigen::Vector2i>* marks = nullptr) {
  const int h = static_cast<int>(lines.size()), w = static_cast<int>(lines.front().size());
  Grid2D g(w, h, res, Cell::Empty);
  for (int y = 0; y < h; ++y) {
    const int row = h - 1 - y;
    for (int x = 0; x < w; ++x) {
      const char c = lines[static_cast<std::size_t>(y)].at(static_cast<std::size_t>(x));
      if (c == '#') g.at(x, row) = Cell::Occupied;
      else if (c == '?') g.at(x, row) = Cell::Unknown;
      else if (c != '.' && marks) (*marks)[c] = Eigen::Vector2i(x, row);
    }
  }
  return g;
}

/// Random grid: each cell Occupied / Unknown with the given probabilities, else Empty; blobs of
/// unknown make frontiers more realistic when `unknown_blobs` > 0.
inline Grid2D randomGrid(std::mt19937& rng, int w, int h, double p_occ, double p_unk, int unknown_blobs = 0,
                         double res = 1.0) {
  Grid2D g(w, h, res, Cell::Empty);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (auto& c : g.cells) {
    const double v = u(rng);
    c = v < p_occ ? Cell::Occupied : (v < p_occ + p_unk ? Cell::Unknown : Cell::Empty);
  }
  std::uniform_int_distribution<int> ux(0, w - 1), uy(0, h - 1), ur(2, std::max(3, std::min(w, h) / 4));
  for (int b = 0; b < unknown_blobs; ++b) {
    const int cx = ux(rng), cy = uy(rng), r = ur(rng);
    for (int y = std::max(0, cy - r); y <= std::min(h - 1, cy + r); ++y)
      for (int x = std::max(0, cx - r); x <= std::min(w - 1, cx + r); ++x)
        if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r && g.at(x, y) != Cell::Occupied) g.at(x, y) = Cell::Unknown;
  }
  return g;
}

/// Office-like grid (as in the planning benchmark, scaled down): rooms of `room` cells with
/// one-cell walls and a door in every wall, random boxes, and known only within `view_r` cells of
/// a few random viewpoints (the rest Unknown): long frontiers, occluders near them, doors.
inline Grid2D officeLikeGrid(std::mt19937& rng, int w, int h, int room, int view_r, double res = 1.0) {
  Grid2D truth(w, h, res, Cell::Empty);
  const int door_lo = room / 3, door_hi = room / 3 + std::max(2, room / 4);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool wall_x = x % room == 0, wall_y = y % room == 0;
      const bool door_x = wall_x && y % room >= door_lo && y % room < door_hi;
      const bool door_y = wall_y && x % room >= door_lo && x % room < door_hi;
      if ((wall_x && !door_x) || (wall_y && !door_y)) truth.at(x, y) = Cell::Occupied;
    }
  std::uniform_int_distribution<int> ux(0, w - 1), uy(0, h - 1), ul(1, std::max(2, room / 4));
  for (int k = 0; k < w * h / 150; ++k) {
    const int x0 = ux(rng), y0 = uy(rng), bw = ul(rng), bh = ul(rng);
    for (int y = y0; y < std::min(h, y0 + bh); ++y)
      for (int x = x0; x < std::min(w, x0 + bw); ++x) truth.at(x, y) = Cell::Occupied;
  }
  Grid2D g = truth;
  std::fill(g.cells.begin(), g.cells.end(), Cell::Unknown);
  for (int v = 0; v < 4; ++v) {
    const int cx = ux(rng), cy = uy(rng);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= view_r * view_r) g.at(x, y) = truth.at(x, y);
  }
  return g;
}

/// Does the closed square of cell (x, y) touch the segment between the centres of a and b?
/// Exact: coordinates doubled so that centres are odd integers.
inline bool squareTouchesSegment(Eigen::Vector2i a, Eigen::Vector2i b, int x, int y) {
  const long long px = 2LL * a.x() + 1, py = 2LL * a.y() + 1, qx = 2LL * b.x() + 1, qy = 2LL * b.y() + 1;
  const long long x0 = 2LL * x, x1 = x0 + 2, y0 = 2LL * y, y1 = y0 + 2;
  if (std::max(std::min(px, qx), x0) > std::min(std::max(px, qx), x1)) return false;
  if (std::max(std::min(py, qy), y0) > std::min(std::max(py, qy), y1)) return false;
  int pos = 0, neg = 0;
  const long long cx[4] = {x0, x1, x0, x1}, cy[4] = {y0, y0, y1, y1};
  for (int k = 0; k < 4; ++k) {
    const long long f = (qx - px) * (cy[k] - py) - (qy - py) * (cx[k] - px);
    if (f > 0) ++pos;
    if (f < 0) ++neg;
  }
  return !(pos == 4 || neg == 4);
}

/// Brute force: every cell strictly between a and b whose square touches the segment is Empty.
inline bool bruteVisible(const Grid2D& g, Eigen::Vector2i a, Eigen::Vector2i b) {
  for (int y = std::min(a.y(), b.y()); y <= std::max(a.y(), b.y()); ++y)
    for (int x = std::min(a.x(), b.x()); x <= std::max(a.x(), b.x()); ++x) {
      if ((x == a.x() && y == a.y()) || (x == b.x() && y == b.y())) continue;
      if (squareTouchesSegment(a, b, x, y) && g.at(x, y) != Cell::Empty) return false;
    }
  return true;
}

/// Independent classification by brute force over every cell pair (docs/camera-model.md §6, CSpace.hpp):
/// distances to every occupied / unknown cell, and the visibility of EVERY unknown cell within
/// R_blind (not only frontier cells) by the exact square/segment test.
struct Brute {
  std::vector<ConfigClass> cls;
  std::vector<double> clearance_cells;
  std::vector<std::uint8_t> overlap, plannable;
};

inline Brute bruteClassify(const Grid2D& g, double rho_cells, double blind_cells, double cap_cells) {
  Brute b;
  const std::size_t n = g.cells.size();
  b.cls.resize(n);
  b.clearance_cells.resize(n);
  b.overlap.resize(n);
  b.plannable.resize(n);
  const double rho2 = rho_cells * rho_cells - 1e-9, blind2 = blind_cells * blind_cells + 1e-9;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      double d_occ2 = 1e18, d_unk2 = 1e18;
      for (int v = 0; v < g.height; ++v)
        for (int u = 0; u < g.width; ++u) {
          const double d2 = double(u - x) * (u - x) + double(v - y) * (v - y);
          if (g.at(u, v) == Cell::Occupied) d_occ2 = std::min(d_occ2, d2);
          if (g.at(u, v) == Cell::Unknown) d_unk2 = std::min(d_unk2, d2);
        }
      const std::size_t i = g.index(x, y);
      b.clearance_cells[i] = std::min(std::sqrt(d_occ2), cap_cells);
      const Cell c = g.at(x, y);
      b.plannable[i] = c != Cell::Occupied && d_occ2 >= rho2;
      b.overlap[i] = c == Cell::Unknown || d_unk2 < rho2;
      if (c == Cell::Unknown) b.cls[i] = ConfigClass::Unknown;
      else if (!b.plannable[i] || b.overlap[i]) b.cls[i] = ConfigClass::Collision;
      else {
        bool sees = false;
        for (int v = 0; v < g.height && !sees; ++v)
          for (int u = 0; u < g.width && !sees; ++u) {
            if (g.at(u, v) != Cell::Unknown) continue;
            const double d2 = double(u - x) * (u - x) + double(v - y) * (v - y);
            if (d2 <= blind2 && bruteVisible(g, {x, y}, {u, v})) sees = true;
          }
        b.cls[i] = sees ? ConfigClass::PhysicalSafe : ConfigClass::VisionSafe;
      }
    }
  return b;
}

}  // namespace rangenav::test
