#include "camera/ScannerModel.hpp"

#include <Eigen/LU>
#include <cmath>

#include "camera/Equations.hpp"
#include "core/Error.hpp"
#include "core/Geometry.hpp"
#include "core/Limits.hpp"

namespace rangenav {

std::string toString(ModelKind k) {
  switch (k) {
    case ModelKind::Mirror: return "mirror";
    case ModelKind::Orthogonal: return "orthogonal";
    case ModelKind::AzimuthElevation: return "azimuth-elevation";
  }
  return "?";
}
std::string toString(AngleStep s) { return s == AngleStep::Intervals ? "intervals" : "pixels"; }

ModelKind modelKindFromString(const std::string& s, const std::string& where) {
  if (s == "mirror") return ModelKind::Mirror;
  if (s == "orthogonal") return ModelKind::Orthogonal;
  if (s == "azimuth-elevation") return ModelKind::AzimuthElevation;
  throw ConfigError(where + ": unknown model '" + s + "' (expected mirror, orthogonal or azimuth-elevation)");
}
AngleStep angleStepFromString(const std::string& s, const std::string& where) {
  if (s == "intervals") return AngleStep::Intervals;
  if (s == "pixels") return AngleStep::Pixels;
  throw ConfigError(where + ": unknown angle_step '" + s + "' (expected intervals or pixels)");
}

double ScannerParams::ambiguityUnits() const { return std::ldexp(1.0, range_bits); }

void checkImageSize(int rows, int cols, const ScannerParams& p, const std::string& what) {
  if (rows != p.rows || cols != p.cols)
    throw InputError(what + " is " + std::to_string(rows) + "x" + std::to_string(cols) + " (rows x cols) but the model expects " +
                     std::to_string(p.rows) + "x" + std::to_string(p.cols));
}

void validate(const ScannerParams& p, const std::string& where) {
  auto bad = [&](const char* key, const std::string& what) {
    throw ConfigError(where + ": key '" + key + "' " + what);
  };
  if (p.rows < 2) bad("rows", "must be at least 2, got " + std::to_string(p.rows));
  if (p.cols < 2) bad("cols", "must be at least 2, got " + std::to_string(p.cols));
  if (p.rows > 65536) bad("rows", "must be at most 65536");
  if (p.cols > 65536) bad("cols", "must be at most 65536");
  if (static_cast<long long>(p.rows) * p.cols > kMaxImagePixels)
    bad("cols", "and 'rows' give " + std::to_string(static_cast<long long>(p.rows) * p.cols) +
                    " pixels, more than the limit of " + std::to_string(kMaxImagePixels) + " (docs/limits.md)");
  const double h = rad2deg(p.h_fov_rad), v = rad2deg(p.v_fov_rad);
  if (!(h > 0 && h < 180)) bad("h_fov_deg", "must be in (0, 180) degrees, got " + std::to_string(h));
  if (!(v > 0 && v < 180)) bad("v_fov_deg", "must be in (0, 180) degrees, got " + std::to_string(v));
  if (!(std::fabs(rad2deg(p.h_offset_rad)) < 90)) bad("h_offset_deg", "must be in (-90, 90) degrees");
  if (!(std::fabs(rad2deg(p.v_offset_rad)) < 90)) bad("v_offset_deg", "must be in (-90, 90) degrees");
  if (std::fabs(p.h_offset_rad) + p.h_fov_rad / 2 >= deg2rad(90)) bad("h_fov_deg", "with h_offset_deg reaches 90 degrees off axis");
  if (std::fabs(p.v_offset_rad) + p.v_fov_rad / 2 >= deg2rad(90)) bad("v_fov_deg", "with v_offset_deg reaches 90 degrees off axis");
  if (!(p.range_unit_m > 0) || !std::isfinite(p.range_unit_m)) bad("range_unit_m", "must be > 0");
  if (!std::isfinite(p.standoff_units) || p.standoff_units < 0) bad("standoff_units", "must be >= 0");
  if (!(p.h1_m >= 0) || !std::isfinite(p.h1_m)) bad("h1_m", "must be >= 0");
  if (!(p.h2_m >= 0) || !std::isfinite(p.h2_m)) bad("h2_m", "must be >= 0");
  if (!std::isfinite(p.l_m)) bad("l_m", "must be finite");
  const double g = rad2deg(p.facet_slope_rad), t = rad2deg(p.nod_angle_rad);
  if (!(g > 0 && g < 90)) bad("facet_slope_deg", "must be in (0, 90) degrees");
  if (!(t > 0 && t < 90)) bad("nod_angle_deg", "must be in (0, 90) degrees");
  if (p.range_bits < 1 || p.range_bits > 31) bad("range_bits", "must be in [1, 31]");
}

void mirrorExitPoint(const ScannerParams& p, double a, double b, Eigen::Vector3d& pn, double& s) {
  pn = eq::exitPoint(p.h2_m, eq::exitDepth(p.h1_m, p.facet_slope_rad, a), eq::nodFactor(p.nod_angle_rad, b), std::tan(a));
  s = eq::internalPath(p.l_m, p.h2_m, pn);
}

ScannerModel::ScannerModel(const ScannerParams& params) : p_(params) {
  validate(p_, p_.profile.empty() ? "scanner model" : "scanner model '" + p_.profile + "'");
  if (p_.angle_step == AngleStep::Intervals) {
    dh_ = p_.cols - 1;
    dv_ = p_.rows - 1;
  } else {
    dh_ = p_.cols;
    dv_ = p_.rows;
  }
}

double ScannerModel::alpha(double col) const { return eq::pixelAngle(p_.h_offset_rad, p_.h_fov_rad, p_.cols, dh_, col); }
double ScannerModel::beta(double row) const { return eq::pixelAngle(p_.v_offset_rad, p_.v_fov_rad, p_.rows, dv_, row); }
double ScannerModel::colFromAlpha(double a) const { return eq::pixelIndex(p_.h_offset_rad, p_.h_fov_rad, p_.cols, dh_, a); }
double ScannerModel::rowFromBeta(double b) const { return eq::pixelIndex(p_.v_offset_rad, p_.v_fov_rad, p_.rows, dv_, b); }


PixelRay ScannerModel::rayFromAngles(double a, double b) const {
  PixelRay r;
  r.alpha = a;
  r.beta = b;
  switch (p_.model) {
    case ModelKind::Mirror:
      r.direction = eq::beamDirection(a, b);
      mirrorExitPoint(p_, a, b, r.origin, r.internal_path_m);
      break;
    case ModelKind::Orthogonal:
      r.direction = eq::beamDirection(a, b);
      r.origin.setZero();
      r.internal_path_m = 0.0;
      break;
    case ModelKind::AzimuthElevation:
      r.direction = eq::azimuthElevationDirection(a, b);
      r.origin.setZero();
      r.internal_path_m = 0.0;
      break;
  }
  return r;
}

PixelRay ScannerModel::ray(double row, double col) const { return rayFromAngles(alpha(col), beta(row)); }

Eigen::Vector3d ScannerModel::toPoint(double row, double col, double range_units) const {
  const PixelRay r = ray(row, col);
  return eq::point(r.origin, eq::outerPath(pathLength(range_units), r.internal_path_m), r.direction);  // eq. (5)-(6)
}

PixelCoordinate ScannerModel::fromPoint(const Eigen::Vector3d& p) const {
  if (!(p.z() > 0) || !p.allFinite())
    throw DegenerateError("inverse conversion: point (" + std::to_string(p.x()) + ", " + std::to_string(p.y()) + ", " +
                          std::to_string(p.z()) + ") is not in front of the scanner (z > 0)");
  // Angles of a direction q under this model's direction convention.
  auto anglesOf = [this](const Eigen::Vector3d& q, double& a, double& b) {
    if (p_.model == ModelKind::AzimuthElevation) {
      a = std::atan2(q.x(), q.z());
      b = std::atan2(q.y(), std::hypot(q.x(), q.z()));
    } else {
      b = std::atan2(q.y(), q.z());
      a = std::atan2(q.x(), std::hypot(q.y(), q.z()));
    }
  };
  double a = 0, b = 0;
  anglesOf(p, a, b);
  int it = 0;
  if (p_.model == ModelKind::Mirror) {
    // Eq. (7)-(8) made self-consistent: solve F(a, b) = angles(p - p_n(a, b)) - (a, b) = 0 by
    // Newton with a finite-difference Jacobian; p_n moves millimetres per radian, so the problem is
    // close to linear.
    auto F = [&](double ea, double eb) {
      Eigen::Vector3d pn;
      double s;
      mirrorExitPoint(p_, ea, eb, pn, s);
      double fa, fb;
      anglesOf(p - pn, fa, fb);
      return Eigen::Vector2d(fa - ea, fb - eb);
    };
    for (it = 1; it <= 50; ++it) {
      const Eigen::Vector2d f = F(a, b);
      if (f.cwiseAbs().maxCoeff() < 1e-15) break;
      const double h = 1e-7;
      Eigen::Matrix2d J;
      J.col(0) = (F(a + h, b) - F(a - h, b)) / (2 * h);
      J.col(1) = (F(a, b + h) - F(a, b - h)) / (2 * h);
      const Eigen::Vector2d step = J.inverse() * (-f);
      a += step.x();
      b += step.y();
      if (step.cwiseAbs().maxCoeff() < 1e-14) break;
    }
  }
  const PixelRay r = rayFromAngles(a, b);
  const double r3 = (p - r.origin).norm();
  PixelCoordinate out;
  out.col = colFromAlpha(a);
  out.row = rowFromBeta(b);
  out.range_units = rangeUnits(r3 + r.internal_path_m);
  out.iterations = it;
  const double tol = 1e-6;  // [px] round-off at the image border
  out.in_image = out.row >= -tol && out.row <= p_.rows - 1 + tol && out.col >= -tol && out.col <= p_.cols - 1 + tol;
  return out;
}

}  // namespace rangenav
