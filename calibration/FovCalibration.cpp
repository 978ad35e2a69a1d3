#include "calibration/FovCalibration.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "camera/Equations.hpp"
#include "core/Error.hpp"
#include "core/Geometry.hpp"

namespace rangenav {

namespace {

std::string targetName(const FovTarget& t, std::size_t i) {
  return "target " + (t.id.empty() ? "#" + std::to_string(i) : "'" + t.id + "'");
}

std::string vec(const Eigen::Vector3d& p) {
  return "(" + std::to_string(p.x()) + ", " + std::to_string(p.y()) + ", " + std::to_string(p.z()) + ")";
}

/// Straight-line least squares y = c0 + c1 t with standard errors from the residual variance.
struct LineFit {
  double c0 = 0, c1 = 0, s0 = 0, s1 = 0, corr = 0;
};

LineFit fitLine(const Eigen::VectorXd& t, const Eigen::VectorXd& y) {
  const Eigen::Index n = t.size();
  Eigen::MatrixXd A(n, 2);
  A.col(0).setOnes();
  A.col(1) = t;
  const Eigen::Vector2d c = A.colPivHouseholderQr().solve(y);
  const Eigen::VectorXd r = A * c - y;
  const double s2 = r.squaredNorm() / static_cast<double>(n - 2);
  const Eigen::Matrix2d cov = s2 * (A.transpose() * A).inverse();
  LineFit f;
  f.c0 = c(0);
  f.c1 = c(1);
  f.s0 = std::sqrt(cov(0, 0));
  f.s1 = std::sqrt(cov(1, 1));
  f.corr = (f.s0 > 0 && f.s1 > 0) ? cov(0, 1) / (f.s0 * f.s1) : 0.0;
  return f;
}

}  // namespace

TargetAngles targetAngles(const Eigen::Vector3d& p, const ScannerParams& params, const FovOptions& options) {
  if (!p.allFinite()) throw InputError("FOV calibration: point " + vec(p) + " is not finite");
  if (!(p.z() > 0))
    throw InputError("FOV calibration: point " + vec(p) + " is behind the scanner (expected z > 0)");
  TargetAngles t;
  const double x = p.x(), y = p.y(), z = p.z();
  switch (params.model) {
    case ModelKind::AzimuthElevation:
      // d = (cos b sin a, sin b, cos b cos a) from the origin.
      t.alpha_ap = t.alpha = std::atan2(x, z);
      t.beta_ap = t.beta = std::atan2(y, std::hypot(x, z));
      return t;
    case ModelKind::Orthogonal:
      // d = (sin a, cos a sin b, cos a cos b) from the origin: eq. (7)-(8) with p_n = 0.
      eq::exactAngles(p, Eigen::Vector3d::Zero(), t.alpha, t.beta);
      t.alpha_ap = t.alpha;
      t.beta_ap = t.beta;
      return t;
    case ModelKind::Mirror: break;
  }
  // 1. Virtual foci.
  eq::approximateAngles(p, params.h2_m, t.alpha_ap, t.beta_ap);
  double a = t.alpha_ap, b = t.beta_ap;
  const int max_it = options.iterate ? std::max(1, options.max_angle_iterations) : 1;
  for (int it = 1; it <= max_it; ++it) {
    // 2. Exit point p_n on the nodding mirror (eq. 3) at the current angles.
    Eigen::Vector3d pn;
    double s;
    mirrorExitPoint(params, a, b, pn, s);
    // 3. Exact angles (eq. 7-8).
    double na, nb;
    eq::exactAngles(p, pn, na, nb);
    const double change = std::max(std::fabs(na - a), std::fabs(nb - b));
    a = na;
    b = nb;
    t.iterations = it;
    if (change < options.angle_tolerance_rad) break;
  }
  t.alpha = a;
  t.beta = b;
  return t;
}

FovResult calibrateFov(const std::vector<FovTarget>& targets, const ScannerParams& start, const FovOptions& options) {
  const std::size_t n = targets.size();
  if (n < 3)
    throw DegenerateError("FOV calibration: need at least 3 calibration targets, got " + std::to_string(n));
  for (std::size_t i = 0; i < n; ++i) {
    const FovTarget& t = targets[i];
    if (!t.position_m.allFinite() || !std::isfinite(t.row) || !std::isfinite(t.col))
      throw InputError("FOV calibration: " + targetName(t, i) + " has a non-finite position or pixel (expected numbers)");
    if (!(t.position_m.z() > 0))
      throw InputError("FOV calibration: " + targetName(t, i) + " at " + vec(t.position_m) +
                       " is behind the scanner (expected z > 0)");
  }
  const auto [rmin, rmax] = std::minmax_element(targets.begin(), targets.end(),
                                                [](const FovTarget& a, const FovTarget& b) { return a.row < b.row; });
  const auto [cmin, cmax] = std::minmax_element(targets.begin(), targets.end(),
                                                [](const FovTarget& a, const FovTarget& b) { return a.col < b.col; });
  const double tiny = 1e-6;  // [px]
  if (cmax->col - cmin->col < tiny)
    throw DegenerateError("FOV calibration: all " + std::to_string(n) + " targets lie on column " +
                          std::to_string(cmin->col) + ", so H and H0 cannot be separated (expected targets spread over columns)");
  if (rmax->row - rmin->row < tiny)
    throw DegenerateError("FOV calibration: all " + std::to_string(n) + " targets lie on row " +
                          std::to_string(rmin->row) + ", so V and V0 cannot be separated (expected targets spread over rows)");

  // The angle-step convention lives in ScannerModel: u = (alpha(col) - H0) / H for any H, H0.
  const ScannerModel start_model(start);
  const double u_scale = start.h_fov_rad, v_scale = start.v_fov_rad;
  Eigen::VectorXd u(n), v(n), a(n), b(n);
  FovResult res;
  std::vector<TargetAngles> angles(n);
  for (std::size_t i = 0; i < n; ++i) {
    const FovTarget& t = targets[i];
    angles[i] = targetAngles(t.position_m, start, options);
    res.max_angle_iterations = std::max(res.max_angle_iterations, angles[i].iterations);
    u(i) = (start_model.alpha(t.col) - start.h_offset_rad) / u_scale;
    v(i) = (start_model.beta(t.row) - start.v_offset_rad) / v_scale;
    a(i) = angles[i].alpha;
    b(i) = angles[i].beta;
  }
  // 4. Least squares h = A+ a, v = B+ b (erratum applied).
  const LineFit fh = fitLine(u, a), fv = fitLine(v, b);
  res.h_offset_rad = fh.c0;
  res.h_fov_rad = fh.c1;
  res.v_offset_rad = fv.c0;
  res.v_fov_rad = fv.c1;
  res.h_offset_sigma = fh.s0;
  res.h_fov_sigma = fh.s1;
  res.v_offset_sigma = fv.s0;
  res.v_fov_sigma = fv.s1;
  res.h_correlation = fh.corr;
  res.v_correlation = fv.corr;
  if (!(res.h_fov_rad > 0) || !(res.v_fov_rad > 0))
    throw DegenerateError("FOV calibration: fitted H = " + std::to_string(rad2deg(res.h_fov_rad)) + " deg, V = " +
                          std::to_string(rad2deg(res.v_fov_rad)) +
                          " deg (expected both > 0: are rows/columns of the targets mirrored?)");
  res.params = start;
  res.params.h_fov_rad = res.h_fov_rad;
  res.params.v_fov_rad = res.v_fov_rad;
  res.params.h_offset_rad = res.h_offset_rad;
  res.params.v_offset_rad = res.v_offset_rad;
  const ScannerModel fitted(res.params);  // validates the fitted FOV

  double sa = 0, sb = 0, sp = 0;
  res.residuals.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    FovTargetResidual& r = res.residuals[i];
    r.id = targets[i].id;
    r.row = targets[i].row;
    r.col = targets[i].col;
    r.alpha = a(i);
    r.beta = b(i);
    r.alpha_residual_deg = rad2deg(res.h_offset_rad + res.h_fov_rad * u(i) - a(i));
    r.beta_residual_deg = rad2deg(res.v_offset_rad + res.v_fov_rad * v(i) - b(i));
    r.col_residual_px = fitted.colFromAlpha(a(i)) - r.col;
    r.row_residual_px = fitted.rowFromBeta(b(i)) - r.row;
    r.residual_deg = std::hypot(r.alpha_residual_deg, r.beta_residual_deg);
    r.residual_px = std::hypot(r.col_residual_px, r.row_residual_px);
    sa += r.alpha_residual_deg * r.alpha_residual_deg;
    sb += r.beta_residual_deg * r.beta_residual_deg;
    sp += r.residual_px * r.residual_px;
  }
  res.rms_alpha_deg = std::sqrt(sa / static_cast<double>(n));
  res.rms_beta_deg = std::sqrt(sb / static_cast<double>(n));
  res.rms_px = std::sqrt(sp / static_cast<double>(n));
  std::stable_sort(res.residuals.begin(), res.residuals.end(),
                   [](const FovTargetResidual& x, const FovTargetResidual& y) { return x.residual_px > y.residual_px; });
  return res;
}

}  // namespace rangenav
