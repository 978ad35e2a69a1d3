#pragma once
/// \file Equations.hpp
/// The camera model of the Perceptron 5000, equation by equation, numbered as in the paper this
/// project implements (Dørum, Hoover, Jones: "Calibration and Control for Range Imaging in Mobile
/// Robot Navigation", §2.2 and §2.3.2). Everything that evaluates the model calls these functions:
/// ScannerModel (forward and inverse maps), ConversionTable (whole images through lookup tables),
/// the simulator, the FOV calibration. Nothing re-derives them.
///
/// Units: the paper's (4)-(6) mix range units and centimetres (r1 and r2 are divided by delta, r3
/// then multiplies a unit direction added to an offset in cm). Here every length is in metres and
/// every angle in radians; the raw range r is turned into a length once, R = (r + r0) * delta.
/// Camera frame: x along the nodding-mirror axis, y up, z out of the scanner (right-handed).
///
/// Symbols: H, V fields of view; H0, V0 their offsets; h1 (rotating-mirror axis to the beam r1),
/// h2 (nodding-mirror axis to r1), l (length of r1 at alpha = 0); gamma the facet slope of the
/// rotating mirror, theta the nodding-mirror angle; r0 the standoff [range units], delta the range
/// unit [m per range unit].
#include <Eigen/Core>
#include <cmath>

namespace rangenav::eq {

/// Eq. (1)-(2): mirror angle of a (fractional) pixel index, alpha of a column or beta of a row:
///   angle = offset + fov * ((pixels - 1)/2 - index) / steps
/// The paper's image has n + 1 rows and m + 1 columns, so its n and m are rows - 1 and cols - 1:
/// `steps` is pixels - 1 (the paper: the FOV spans the intervals between pixel centres) or pixels
/// (the USF SegComp conversion code: the FOV spans whole pixels). [rad]
inline double pixelAngle(double offset_rad, double fov_rad, int pixels, double steps, double index) {
  return offset_rad + fov_rad * ((pixels - 1) / 2.0 - index) / steps;
}
/// The inverse of eq. (1)-(2): the (fractional) pixel index that sees `angle_rad`.
inline double pixelIndex(double offset_rad, double fov_rad, int pixels, double steps, double angle_rad) {
  return (pixels - 1) / 2.0 - (angle_rad - offset_rad) * steps / fov_rad;
}

/// Eq. (3), first line: dz = z0 = -h1 (1 - cos alpha) / tan gamma, how far the beam leaves the
/// nodding mirror in front of (dz < 0: behind) its axis. Depends on the column alone. [m]
inline double exitDepth(double h1_m, double facet_slope_rad, double alpha_rad) {
  return -h1_m * (1.0 - std::cos(alpha_rad)) / std::tan(facet_slope_rad);
}
/// Eq. (3)'s factor tan(theta + beta/2), which depends on the row alone. [1]
inline double nodFactor(double nod_angle_rad, double beta_rad) { return std::tan(nod_angle_rad + beta_rad / 2.0); }
/// Eq. (3): the exit point p_n = (x0, y0, z0) on the nodding mirror, from dz (column), the nod
/// factor t (row) and tan alpha (column):
///   y0 = dz * t,   x0 = (h2 + y0) * tan alpha,   z0 = dz            [m]
inline Eigen::Vector3d exitPoint(double h2_m, double dz_m, double nod_factor, double tan_alpha) {
  const double y0 = dz_m * nod_factor;
  const double x0 = (h2_m + y0) * tan_alpha;
  return Eigen::Vector3d(x0, y0, dz_m);
}

/// Eq. (4), the internal part of the beam from the laser to p_n:
///   s = r1 + r2 = (l + dz) + sqrt(x0^2 + (h2 + y0)^2)                 [m]
/// With l = -h2 (the default) s is 0 at the image centre (alpha = 0).
inline double internalPath(double l_m, double h2_m, const Eigen::Vector3d& p_n) {
  const double x0 = p_n.x(), y0 = p_n.y(), dz = p_n.z();
  return (l_m + dz) + std::sqrt(x0 * x0 + (h2_m + y0) * (h2_m + y0));
}
/// Eq. (4): the whole beam, R = r1 + r2 + r3 = (r + r0) * delta, of a raw range r. [m]
inline double beamLength(double range_units, double standoff_units, double range_unit_m) {
  return (range_units + standoff_units) * range_unit_m;
}
/// Eq. (4) backwards: the raw range r = R / delta - r0 of a beam length R. [range units]
inline double rangeUnits(double beam_length_m, double standoff_units, double range_unit_m) {
  return beam_length_m / range_unit_m - standoff_units;
}
/// Eq. (5): the part of the beam outside the scanner, r3 = R - (r1 + r2). [m]
inline double outerPath(double beam_length_m, double internal_path_m) { return beam_length_m - internal_path_m; }

/// Eq. (6)'s direction of the outgoing beam, d = (sin alpha, cos alpha sin beta, cos alpha cos beta),
/// a unit vector (the exact reflection off the nodding mirror when gamma = 45 deg). The
/// orthogonal-axis spherical model uses the same direction from the origin.
inline Eigen::Vector3d beamDirection(double alpha_rad, double beta_rad) {
  const double ca = std::cos(alpha_rad);
  return Eigen::Vector3d(std::sin(alpha_rad), ca * std::sin(beta_rad), ca * std::cos(beta_rad));
}
/// The azimuth-elevation spherical model's direction, (cos beta sin alpha, sin beta, cos beta cos alpha).
inline Eigen::Vector3d azimuthElevationDirection(double alpha_rad, double beta_rad) {
  const double cb = std::cos(beta_rad);
  return Eigen::Vector3d(cb * std::sin(alpha_rad), std::sin(beta_rad), cb * std::cos(alpha_rad));
}
/// Eq. (6): the measured point p = p_n + r3 * d. [m]
inline Eigen::Vector3d point(const Eigen::Vector3d& p_n, double outer_path_m, const Eigen::Vector3d& d) {
  return p_n + outer_path_m * d;
}

/// The angles at which the beam reaches a known point p (the FOV calibration, §2.3.2), first
/// approximately, from virtual foci, ignoring that p_n moves with the angles:
///   beta_ap = atan(y / z),   alpha_ap = atan(x cos beta_ap / (z + h2))
inline void approximateAngles(const Eigen::Vector3d& p, double h2_m, double& alpha_rad, double& beta_rad) {
  beta_rad = std::atan2(p.y(), p.z());
  alpha_rad = std::atan2(p.x() * std::cos(beta_rad), p.z() + h2_m);
}
/// Eq. (7)-(8): the exact angles, given the exit point p_n = (x0, y0, z0) of the beam to p
/// (eq. (3) at the approximate angles; iterating the two steps converges to the angles whose beam
/// passes through p, the paper stops after one):
///   beta = atan((y - y0) / (z - z0)),   alpha = atan((x - x0) cos beta / (z - z0))
/// With p_n = 0 this inverts the orthogonal-axis direction of eq. (6).
inline void exactAngles(const Eigen::Vector3d& p, const Eigen::Vector3d& p_n, double& alpha_rad, double& beta_rad) {
  beta_rad = std::atan2(p.y() - p_n.y(), p.z() - p_n.z());
  alpha_rad = std::atan2((p.x() - p_n.x()) * std::cos(beta_rad), p.z() - p_n.z());
}

// Eq. (9)-(12) fit the FOV: (9)-(10) are eq. (1)-(2) written for the calibration targets i, and
// (11)-(12) solve the two straight lines by least squares (calibration/FovCalibration.cpp). The
// paper prints (11)-(12) with their right-hand sides swapped; the horizontal fit uses the alpha_i
// and the vertical fit the beta_i: h = A+ a and v = B+ b, with a = (... alpha_i ...) and
// b = (... beta_i ...).

}  // namespace rangenav::eq
