#pragma once
/// \file ScannerModel.hpp
/// Camera models of the Perceptron 5000 scanning laser range camera (paper §2.2, docs/camera-model.md §1):
/// the mirror model with the beam's exit point p_n on the nodding mirror and the internal path
/// s = r1 + r2, and the two simplified spherical models kept for comparison.
/// Plain C++ and Eigen; SI units inside (m, rad).
#include <Eigen/Core>
#include <string>

namespace rangenav {

enum class ModelKind { Mirror, Orthogonal, AzimuthElevation };
/// How pixel indices map to mirror angles (docs/camera-model.md §1).
enum class AngleStep {
  Intervals,  ///< paper eq. (1)-(2): the FOV spans cols-1 (rows-1) intervals
  Pixels      ///< USF SegComp code: the FOV spans cols (rows) pixels
};

std::string toString(ModelKind k);
std::string toString(AngleStep s);
ModelKind modelKindFromString(const std::string& s, const std::string& where);
AngleStep angleStepFromString(const std::string& s, const std::string& where);

/// Every parameter of the camera model. Field names follow the model YAML keys with their unit:
/// the file's `h_fov_deg` is `h_fov_rad` here (converted once, at parse time).
struct ScannerParams {
  ModelKind model = ModelKind::Mirror;
  int rows = 512;                 ///< image rows (paper's n + 1)
  int cols = 512;                 ///< image columns (paper's m + 1)
  double h_fov_rad = 0.0;         ///< H [rad]
  double v_fov_rad = 0.0;         ///< V [rad]
  double h_offset_rad = 0.0;      ///< H0 [rad]
  double v_offset_rad = 0.0;      ///< V0 [rad]
  double standoff_units = 0.0;    ///< r0 [range units]
  double range_unit_m = 0.0;      ///< delta [m per range unit]
  double h1_m = 0.030;            ///< rotating-mirror axis to beam r1 [m]
  double h2_m = 0.055;            ///< nodding-mirror axis to beam r1 [m]
  double l_m = -0.055;            ///< length of r1 at alpha = 0 [m]
  double facet_slope_rad = 0.0;   ///< gamma [rad]
  double nod_angle_rad = 0.0;     ///< theta [rad]
  AngleStep angle_step = AngleStep::Intervals;
  int range_bits = 12;            ///< raw range word width [bits]
  std::string profile;            ///< built-in profile these values started from ("" if none)

  double standoffDistance() const { return standoff_units * range_unit_m; }     ///< r0*delta [m]
  double ambiguityUnits() const;                                                ///< 2^bits [range units]: raw ranges wrap modulo this
  double ambiguityInterval() const { return ambiguityUnits() * range_unit_m; }  ///< delta*2^bits [m]
  double maxRangeUnits() const { return ambiguityUnits() - 1.0; }               ///< 2^bits - 1
  double maxPathLength() const { return (standoff_units + maxRangeUnits()) * range_unit_m; }  ///< [m]
};

/// Throws ConfigError naming `where` and the key when a value is out of range.
void validate(const ScannerParams& p, const std::string& where);

/// The one image-size check: InputError "<what> is RxC (rows x cols) but the model expects RxC"
/// unless an image of rows x cols pixels fits the model `p`.
void checkImageSize(int rows, int cols, const ScannerParams& p, const std::string& what);

/// One pixel's ray: the point where the beam leaves the scanner, its unit direction and the
/// internal path length from the laser diode to that point.
struct PixelRay {
  Eigen::Vector3d origin;      ///< p_n [m] (zero for the spherical models)
  Eigen::Vector3d direction;   ///< unit vector
  double internal_path_m;      ///< s = r1 + r2 [m] (zero for the spherical models)
  double alpha;                ///< [rad]
  double beta;                 ///< [rad]
};

/// The inverse of the forward conversion.
struct PixelCoordinate {
  double row;
  double col;
  double range_units;   ///< raw range r [range units], unwrapped
  bool in_image;        ///< row and col inside [0, rows-1] x [0, cols-1]
  int iterations;       ///< solver iterations used
};

class ScannerModel {
public:
  explicit ScannerModel(const ScannerParams& params);

  const ScannerParams& params() const { return p_; }
  ModelKind kind() const { return p_.model; }

  double alpha(double col) const;   ///< horizontal mirror angle of a (fractional) column [rad]
  double beta(double row) const;    ///< vertical mirror angle of a (fractional) row [rad]
  double colFromAlpha(double alpha) const;
  double rowFromBeta(double beta) const;

  /// Ray of a (fractional) pixel under this model.
  PixelRay ray(double row, double col) const;
  /// Same for explicit mirror angles.
  PixelRay rayFromAngles(double alpha, double beta) const;

  /// True beam length R = (r + r0) * delta [m] for a raw range value r.
  double pathLength(double range_units) const { return (range_units + p_.standoff_units) * p_.range_unit_m; }
  /// Raw range value r for a beam length R [m].
  double rangeUnits(double path_length_m) const { return path_length_m / p_.range_unit_m - p_.standoff_units; }

  /// Forward conversion (row, col, r) -> (x, y, z) [m], scanner frame. Evaluates the model
  /// directly (trigonometry every call); use ConversionTable for whole images.
  Eigen::Vector3d toPoint(double row, double col, double range_units) const;

  /// Inverse conversion (x, y, z) -> (row, col, r): solves for the mirror angles by Newton
  /// iteration. Throws DegenerateError for points the model cannot see (behind the scanner).
  PixelCoordinate fromPoint(const Eigen::Vector3d& p) const;

private:
  ScannerParams p_;
  double dh_ = 1.0, dv_ = 1.0;  // angle-step denominators
};

/// Computes the exit point p_n and internal path s of the mirror model at (alpha, beta).
void mirrorExitPoint(const ScannerParams& p, double alpha, double beta, Eigen::Vector3d& pn, double& s);

}  // namespace rangenav
