#pragma once
/// \file Geometry.hpp
/// Small geometry helpers on Eigen: least-squares planes and angles between planes.
#include <Eigen/Core>
#include <vector>

namespace rangenav {

/// A plane n·p = d with |n| = 1.
struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double d = 0.0;  ///< [m] signed offset along the normal
  double distance(const Eigen::Vector3d& p) const { return normal.dot(p) - d; }
};

/// Residual statistics of points against a plane.
struct PlaneFitStats {
  std::size_t points = 0;
  double rms_m = 0.0;  ///< [m]
  double max_m = 0.0;  ///< [m] largest absolute residual
};

/// Total-least-squares plane through the points (smallest eigenvector of the scatter matrix).
/// The normal is oriented so that d >= 0 (pointing away from the origin). Throws DegenerateError
/// with fewer than three points or when they are collinear.
Plane fitPlaneLeastSquares(const std::vector<Eigen::Vector3d>& pts);

/// The least-squares plane through points with centroid `mean` and scatter matrix `scatter`
/// (sum of (p - mean)(p - mean)^T): the eigenvector of the smallest eigenvalue as the normal,
/// oriented so that d >= 0. False (and `out` unchanged) when the points are collinear: the middle
/// eigenvalue at most 1e-12 times max(1, the largest).
bool planeFromScatter(const Eigen::Matrix3d& scatter, const Eigen::Vector3d& mean, Plane& out);

PlaneFitStats planeResiduals(const Plane& plane, const std::vector<Eigen::Vector3d>& pts);

/// Angle between two plane normals [rad], in [0, pi].
double angleBetweenNormals(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

/// SegComp angle measure (docs/camera-model.md §5): both normals flipped to n_z >= 0, angle folded into
/// [0, pi/2] [rad].
double segcompAngle(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

constexpr double kPi = 3.14159265358979323846;
constexpr double deg2rad(double d) { return d * kPi / 180.0; }
constexpr double rad2deg(double r) { return r * 180.0 / kPi; }

}  // namespace rangenav
