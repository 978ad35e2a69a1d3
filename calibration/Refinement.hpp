#pragma once
/// \file Refinement.hpp
/// Joint refinement of the camera model (beyond the paper): one nonlinear least-squares problem
/// (Eigen's Levenberg-Marquardt, MINPACK port) over H, V, H0, V0, r0, delta and, where the data can
/// separate them, h2, h1, theta and l. Observations:
///   - calibration targets: predicted pixel (ScannerModel::fromPoint of the surveyed position)
///     minus observed pixel, divided by hypot(pixel_sigma_px, survey sigma across the ray in
///     pixels); and, when the target's range is given, (predicted - observed range units) * delta
///     divided by sqrt(range_sigma_m^2 + survey_sigma_m^2 [+ delta^2 / 12 for a whole-unit range]);
///   - plane images: for a sample of valid pixels, the signed distance of toPoint(row, col, r) to
///     that image's plane divided by sqrt(range_sigma_m^2 + delta^2 / 12): raw ranges in whole
///     units carry their rounding error (variance 1/12 unit^2) on top of the range noise (images
///     whose ranges are not all whole numbers get range_sigma_m alone). Each plane's pose is a
///     nuisance parameter, z = c0 + c1 x + c2 y (so planes must face the scanner);
///   - measured plane distances (as in §2.3.1): the images with equal distance_m are one plane
///     position, measured once, so they share that measurement's error. Each position gives ONE
///     residual, (mean c0 of its images - distance_m) / plane_distance_sigma_m. (One residual per
///     image would count the same tape reading once per image and make r0 and delta look twice
///     as certain as they are with 4 images per position.)
/// Range noise is noise in raw range units, so the range residuals (target ranges and plane points)
/// are expressed in metres at the STARTING delta (scaled by delta_start / delta): in plain metres
/// their noise would scale with delta and least squares would bias delta low.
/// gamma is never estimated: it enters the model only through h1 / tan(gamma), so it cannot be
/// told apart from h1.
///
/// Which parameters are held fixed (the identifiability rule). With J the weighted Jacobian at the
/// current solution and N = J^T J scaled to a unit diagonal (Jacobi scaling), the candidates are
/// taken one at a time in the order of RefineParam (the paper's six first, then h2, h1, theta, l),
/// each time together with all nuisance plane parameters and the candidates already accepted.
/// A candidate is HELD FIXED at its starting value when
///   (1) no observation depends on it (zero column), or
///   (2) the smallest eigenvalue of that scaled N, relative to its largest, is below
///       min_relative_eigenvalue (1e-8: its column is nearly a combination of the others), or
///   (3) its correlation with an accepted candidate, from the inverse of that N, exceeds
///       max_abs_correlation (0.999) in absolute value.
/// The rule is applied at the start values, the problem is solved, the rule is applied again at
/// the solution, and if it holds a different set the problem is re-solved from the start values
/// without them. Sigmas: covariance s^2 (J^T J)^-1 with s^2 = sum(r^2) / (m - n), over the estimated
/// parameters and the nuisance planes. Per observation group the result also gives chi^2 and its
/// redundancy (RefineGroup), whose ratio is about 1 when that group's sigmas are right.
#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "calibration/FovCalibration.hpp"
#include "camera/ScannerModel.hpp"
#include "core/Geometry.hpp"
#include "core/RangeImage.hpp"

namespace rangenav {

/// Candidate parameters, in priority order for the identifiability rule.
enum class RefineParam { HFov, VFov, HOffset, VOffset, Standoff, RangeUnit, H2, H1, NodAngle, L };

std::vector<RefineParam> allRefineParams();
std::string toString(RefineParam p);   ///< "H", "V", "H0", "V0", "r0", "delta", "h2", "h1", "theta", "l"
std::string unitOf(RefineParam p);     ///< "rad", "range units" or "m"
double getParam(const ScannerParams& s, RefineParam p);   ///< value in SI (rad, range units, m)
void setParam(ScannerParams& s, RefineParam p, double value);

/// One image of a plane facing the scanner.
struct PlaneObservation {
  std::string name;          ///< used in messages (file name)
  RangeImage image;          ///< raw ranges, unwrapped (pixels that wrapped must be invalid)
  /// Measured distance of the plane along the z axis [m], NaN if not measured.
  double distance_m = std::numeric_limits<double>::quiet_NaN();
};

struct RefineOptions {
  std::vector<RefineParam> candidates = allRefineParams();  ///< parameters that may be estimated
  double pixel_sigma_px = 0.1;          ///< target pixel position sigma [px]
  /// Target survey sigma per axis [m]; adds survey_sigma_m / distance (as pixels) to each target's
  /// pixel sigma and survey_sigma_m to its range sigma.
  double survey_sigma_m = 0.001;
  double range_sigma_m = 0.002;         ///< range sigma of plane pixels and target ranges [m]
  double plane_distance_sigma_m = 0.001;  ///< sigma of a measured plane distance [m]
  int samples_per_plane = 300;          ///< valid pixels used per plane image (evenly taken)
  double min_relative_eigenvalue = 1e-8;  ///< rule (2) [-]
  double max_abs_correlation = 0.999;     ///< rule (3) [-]
  int max_function_evaluations = 400;   ///< Levenberg-Marquardt budget per solve
  double tolerance = 1e-10;             ///< relative tolerance on x and on the cost [-]
};

struct RefinedParameter {
  RefineParam which = RefineParam::HFov;
  std::string name;        ///< toString(which)
  std::string unit;        ///< unitOf(which)
  double start = 0.0;      ///< starting value [unit]
  double value = 0.0;      ///< refined value (= start when held fixed) [unit]
  double sigma = 0.0;      ///< standard error [unit]; 0 when held fixed
  bool estimated = false;
  std::string held_reason; ///< why it was held fixed ("" when estimated)
};

struct RefinedPlane {
  std::string name;
  Plane plane;             ///< fitted pose (nuisance)
  int points = 0;          ///< sampled pixels used
  double rms_m = 0.0;      ///< RMS point-to-plane residual [m]
  std::vector<std::size_t> samples;  ///< the sampled pixels, row-major indices (coverage)
};

/// One group of observations at the solution and how well its residuals agree with its sigmas
/// (chi^2 / dof per group, shown next to the unit-weight s).
struct ObservationGroup {
  std::string name;           ///< "target pixels", "target ranges", "plane points", "plane distances"
  std::size_t residuals = 0;  ///< m_g: weighted residuals in the group
  double chi2 = 0.0;          ///< sum of the group's squared weighted residuals [-]
  /// m_g - trace((J^T J)^-1 J_g^T J_g) (= the group's sum of 1 - h_ii of the hat matrix): its share
  /// of the m - n degrees of freedom [-]
  double redundancy = 0.0;
  double variance_factor = 0.0;  ///< chi2 / redundancy: about 1 when the group's sigmas are right [-]
};
using RefineGroup = ObservationGroup;

struct RefineResult {
  ScannerParams params;                       ///< refined parameters
  std::vector<RefinedParameter> parameters;   ///< every candidate, in RefineParam order
  std::vector<RefineParam> estimated;         ///< the estimated ones, in that order
  Eigen::MatrixXd correlation;                ///< correlation of the estimated parameters
  Eigen::MatrixXd covariance;                 ///< covariance of the estimated parameters [SI units^2]
  std::vector<RefinedPlane> planes;
  double sigma0 = 0.0;            ///< a-posteriori unit-weight standard deviation s [-]
  std::vector<ObservationGroup> groups;  ///< per observation group (those with residuals), in the order above
  double rms_pixel_px = 0.0;      ///< RMS target pixel residual [px]
  double rms_target_range_m = 0.0;  ///< RMS target range residual [m] (0 without ranges)
  double rms_plane_m = 0.0;       ///< RMS point-to-plane residual [m] (0 without planes)
  double cost_start = 0.0;        ///< 0.5 sum r^2 at the start [-]
  double cost_final = 0.0;        ///< 0.5 sum r^2 at the solution [-]
  std::size_t residuals = 0;      ///< m
  std::size_t unknowns = 0;       ///< n (estimated + 3 per plane)
  int solves = 0;                 ///< Levenberg-Marquardt runs (re-solves after the rule)
  int function_evaluations = 0;   ///< of the last solve
  bool converged = false;
  std::string status;             ///< Levenberg-Marquardt stop reason of the last solve
};

/// Refines `start` (normally the closed-form results). Throws InputError for non-finite or
/// behind-the-scanner targets, planes that do not face the scanner or bad options,
/// DegenerateError when there are more unknowns than residuals or nothing can be estimated.
RefineResult refineCalibration(const std::vector<FovTarget>& targets, const std::vector<PlaneObservation>& planes,
                               const ScannerParams& start, const RefineOptions& options = {});

}  // namespace rangenav
