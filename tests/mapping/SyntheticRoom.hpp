#pragma once
/// \file SyntheticRoom.hpp
/// Test scene: a closed room of axis-aligned planes with three box obstacles, scanned by a fan of
/// rays from one origin (world frame, z up). Ray casting is analytic (slab test per box), so the
/// hit points are exact up to the float rounding of the cloud. Wall positions avoid voxel
/// boundaries of 5 cm / 10 cm grids.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/Cloud.hpp"

namespace rangenav::test {

struct Box {
  Eigen::Vector3d lo, hi;  ///< [m]
};

struct Room {
  Box interior{Eigen::Vector3d(-3.013, -2.537, -0.012), Eigen::Vector3d(4.087, 3.021, 2.471)};
  std::vector<Box> obstacles{
      {Eigen::Vector3d(1.513, -0.687, -0.012), Eigen::Vector3d(2.117, 0.309, 0.613)},  // low box
      {Eigen::Vector3d(2.531, 1.007, -0.012), Eigen::Vector3d(2.833, 1.291, 2.471)},   // pillar
      {Eigen::Vector3d(1.207, 1.511, 1.733), Eigen::Vector3d(1.911, 2.403, 1.887)}};   // shelf (overhang)

  /// Distance [m] along unit direction d from o (inside the room) to the first surface.
  double cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    double t = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {  // walls, floor, ceiling seen from inside
      if (d[a] > 0) t = std::min(t, (interior.hi[a] - o[a]) / d[a]);
      if (d[a] < 0) t = std::min(t, (interior.lo[a] - o[a]) / d[a]);
    }
    for (const Box& b : obstacles) {  // obstacles seen from outside
      double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
      for (int a = 0; a < 3; ++a) {
        if (d[a] == 0) {
          if (o[a] < b.lo[a] || o[a] > b.hi[a]) t0 = t1 + 1;
          continue;
        }
        double ta = (b.lo[a] - o[a]) / d[a], tb = (b.hi[a] - o[a]) / d[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
      }
      if (t0 <= t1 && t0 > 0) t = std::min(t, t0);
    }
    return t;
  }
};

/// A rows x cols fan: azimuth in [-az, az] over the columns, elevation in [el_lo, el_hi] over the
/// rows, x forward, z up; yaw rotates the fan about z [rad].
inline OrganizedCloud scanRoom(const Room& room, const Eigen::Vector3d& origin, int rows, int cols,
                               double yaw = 0.0, double az = 1.05, double el_lo = -0.75, double el_hi = 0.55) {
  OrganizedCloud c;
  c.rows = rows;
  c.cols = cols;
  c.points.resize(static_cast<std::size_t>(rows) * cols);
  for (int r = 0; r < rows; ++r)
    for (int q = 0; q < cols; ++q) {
      const double a = yaw - az + 2 * az * (q + 0.5) / cols;
      const double e = el_hi - (el_hi - el_lo) * (r + 0.5) / rows;
      const Eigen::Vector3d d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
      const Eigen::Vector3d p = origin + room.cast(origin, d) * d;
      c.points[static_cast<std::size_t>(r) * cols + q] =
          CloudPoint{static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()), 1.0f};
    }
  return c;
}

}  // namespace rangenav::test
