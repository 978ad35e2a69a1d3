#pragma once
/// \file FovCalibration.hpp
/// Field-of-view parameters H, V, H0, V0 from surveyed calibration targets (paper §2.3.2,
/// docs/camera-model.md §1 and §4):
///   1. approximate angles from the virtual foci: beta_ap = atan(y / z),
///      alpha_ap = atan(x cos(beta_ap) / (z + h2));
///   2. the exit point p_n on the nodding mirror from eq. (3) at those angles;
///   3. the exact angles beta = atan((y - y0) / (z - z0)), alpha = atan((x - x0) cos(beta) / (z - z0))
///      (eq. 7-8); steps 2-3 are iterated to convergence (the paper does them once);
///   4. least squares alpha_i = H0 + H u_i and beta_i = V0 + V v_i, with u_i, v_i from the model's
///      angle-step convention (u = ((cols - 1)/2 - col) / Dh, v = ((rows - 1)/2 - row) / Dv).
///      This is the paper's eq. (11)-(12) with the erratum applied: h = A+ a, v = B+ b.
/// Plain structs in, a result struct out; nothing is printed or written.
#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "camera/ScannerModel.hpp"

namespace rangenav {

/// One calibration target: its surveyed position and where it was found in the image.
struct FovTarget {
  std::string id;                 ///< name used in messages and residual tables
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  ///< surveyed position, scanner frame [m]
  double row = 0.0;               ///< observed (sub-)pixel row [px]
  double col = 0.0;               ///< observed (sub-)pixel column [px]
  /// Raw range measured at the target [range units]; NaN when not measured. Not used by the
  /// FOV step (as in the paper); the joint refinement uses it when given.
  double range_units = std::numeric_limits<double>::quiet_NaN();
};

struct FovOptions {
  bool iterate = true;                 ///< iterate steps 2-3 to convergence (false: once, as the paper)
  int max_angle_iterations = 50;       ///< cap on the steps 2-3 iteration
  double angle_tolerance_rad = 1e-14;  ///< stop when both angles change less than this [rad]
};

/// Mirror angles of the beam that hits a point, under the exit-point geometry of `params`
/// (h1, h2, gamma, theta; H, V, H0, V0, r0, delta are not used).
struct TargetAngles {
  double alpha = 0.0;     ///< exact horizontal angle [rad]
  double beta = 0.0;      ///< exact vertical angle [rad]
  double alpha_ap = 0.0;  ///< virtual-focus approximation [rad]
  double beta_ap = 0.0;   ///< virtual-focus approximation [rad]
  int iterations = 0;     ///< steps 2-3 iterations used (0 for the spherical models)
};

/// Angles of point p (scanner frame, z > 0). Throws InputError if p is not finite or z <= 0.
TargetAngles targetAngles(const Eigen::Vector3d& p, const ScannerParams& params, const FovOptions& options = {});

/// Per-target residual of the fitted FOV lines (predicted minus observed).
struct FovTargetResidual {
  std::string id;
  double row = 0.0, col = 0.0;         ///< observed pixel position [px]
  double alpha = 0.0, beta = 0.0;      ///< exact angles of the target [rad]
  double alpha_residual_deg = 0.0;     ///< (H0 + H u) - alpha [deg]
  double beta_residual_deg = 0.0;      ///< (V0 + V v) - beta [deg]
  double col_residual_px = 0.0;        ///< column where the fitted model sees alpha, minus observed col [px]
  double row_residual_px = 0.0;        ///< row where the fitted model sees beta, minus observed row [px]
  double residual_deg = 0.0;           ///< hypot of the two angle residuals [deg]
  double residual_px = 0.0;            ///< hypot of the two pixel residuals [px]
};

struct FovResult {
  ScannerParams params;           ///< the starting params with H, V, H0, V0 replaced by the fit
  double h_fov_rad = 0.0;         ///< H [rad]
  double v_fov_rad = 0.0;         ///< V [rad]
  double h_offset_rad = 0.0;      ///< H0 [rad]
  double v_offset_rad = 0.0;      ///< V0 [rad]
  double h_fov_sigma = 0.0;       ///< standard error of H from the residual variance [rad]
  double v_fov_sigma = 0.0;       ///< [rad]
  double h_offset_sigma = 0.0;    ///< [rad]
  double v_offset_sigma = 0.0;    ///< [rad]
  double h_correlation = 0.0;     ///< correlation of the H0 and H estimates [-]
  double v_correlation = 0.0;     ///< correlation of the V0 and V estimates [-]
  double rms_alpha_deg = 0.0;     ///< RMS of the alpha residuals [deg]
  double rms_beta_deg = 0.0;      ///< RMS of the beta residuals [deg]
  double rms_px = 0.0;            ///< RMS of residual_px [px]
  int max_angle_iterations = 0;   ///< most steps 2-3 iterations any target needed
  std::vector<FovTargetResidual> residuals;  ///< one per target, worst (largest residual_px) first
};

/// Fits H, V, H0, V0. Errors: fewer than 3 targets or all targets on one row or one column
/// (DegenerateError); a non-finite value or a target with z <= 0 (InputError naming the target).
FovResult calibrateFov(const std::vector<FovTarget>& targets, const ScannerParams& start, const FovOptions& options = {});

}  // namespace rangenav
