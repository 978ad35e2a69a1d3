#include "core/Geometry.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "core/Error.hpp"

namespace rangenav {

Plane fitPlaneLeastSquares(const std::vector<Eigen::Vector3d>& pts) {
  if (pts.size() < 3) throw DegenerateError("plane fit: needs at least 3 points, got " + std::to_string(pts.size()));
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) {
    const Eigen::Vector3d q = p - mean;
    scatter += q * q.transpose();
  }
  Plane pl;
  if (!planeFromScatter(scatter, mean, pl)) throw DegenerateError("plane fit: points are collinear");
  return pl;
}

bool planeFromScatter(const Eigen::Matrix3d& scatter, const Eigen::Vector3d& mean, Plane& out) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(scatter);
  const auto ev = es.eigenvalues();  // ascending
  if (ev(1) <= 1e-12 * std::max(1.0, ev(2))) return false;
  out.normal = es.eigenvectors().col(0).normalized();
  out.d = out.normal.dot(mean);
  if (out.d < 0) {
    out.normal = -out.normal;
    out.d = -out.d;
  }
  return true;
}

PlaneFitStats planeResiduals(const Plane& plane, const std::vector<Eigen::Vector3d>& pts) {
  PlaneFitStats s;
  s.points = pts.size();
  double ss = 0.0;
  for (const auto& p : pts) {
    const double r = plane.distance(p);
    ss += r * r;
    s.max_m = std::max(s.max_m, std::fabs(r));
  }
  s.rms_m = pts.empty() ? 0.0 : std::sqrt(ss / static_cast<double>(pts.size()));
  return s;
}

double angleBetweenNormals(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double c = a.normalized().dot(b.normalized());
  const double s = a.normalized().cross(b.normalized()).norm();
  return std::atan2(s, c);
}

double segcompAngle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d na = a.z() < 0 ? Eigen::Vector3d(-a) : a;
  const Eigen::Vector3d nb = b.z() < 0 ? Eigen::Vector3d(-b) : b;
  double ang = angleBetweenNormals(na, nb);
  if (ang > kPi / 2) ang = kPi - ang;
  return ang;
}

}  // namespace rangenav
