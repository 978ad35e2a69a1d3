#pragma once
/// \file Simulator.hpp
/// The scanner simulator: ray-casts a Scene through any ScannerModel (docs/camera-model.md §1-2) and
/// produces the raw range image the camera would return, with ground truth.
///
/// Per pixel (row, col): the model's ray (origin p_n, unit direction d, internal path s, sensor
/// frame) is intersected exactly with every primitive; the nearest hit at t > 0 gives the true
/// beam length R = s + t. Then:
///   1. R += N(0, noise_m)                          (std::mt19937_64 seeded with `seed`; for every
///                                                    pixel in row-major order one normal draw when
///                                                    noise_m > 0, then one uniform when dropout > 0,
///                                                    so the stream depends on the seed and options
///                                                    only, not on the scene or `threads`)
///   2. R < r0*delta                 -> invalid      (standoff_pixels)
///   3. r = round(R/delta - r0)                      (integer range units, before any wrap)
///   4. r > 2^bits - 1               -> r mod 2^bits (wrapped: valid but wrong; wrapped_pixels)
///   5. r == 0                       -> invalid      (raw 0 means "no return"; zero_pixels)
///   6. with probability `dropout`   -> invalid      (dropout_pixels)
///   no hit                          -> invalid      (no_hit_pixels)
/// Invalid pixels hold range 0, valid 0 and intensity 0. Intensity of a valid pixel is
/// round(mean over k x k sub-pixel rays of 255 * reflectance * |cos(incidence)|), k =
/// intensity_supersample, sub-pixel rays at fractional (row + (i + 0.5)/k - 0.5, col + ...);
/// sub-rays that hit nothing count as 0, so small targets get smooth edges.
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "camera/ScannerModel.hpp"
#include "core/Cloud.hpp"
#include "core/RangeImage.hpp"
#include "sim/Scene.hpp"

namespace rangenav {

struct SimOptions {
  double noise_m = 0.0;            ///< [m] standard deviation of Gaussian noise added to the beam length R
  std::uint64_t seed = 1;          ///< seed of the noise and dropout generator
  double dropout = 0.0;            ///< probability in [0, 1] that an otherwise valid pixel returns nothing
  int intensity_supersample = 1;   ///< k >= 1: intensity averages k x k sub-pixel rays
  int threads = 1;                 ///< ray-casting threads >= 1 (results do not depend on it)
  bool cull = true;                ///< skip objects outside each 16x16 tile's view cone (false: test
                                   ///< every object on every ray; same result, slower)
};

/// Throws ConfigError naming the option when a value is out of range.
void validate(const SimOptions& opts);

struct SimResult {
  RangeImage image;                      ///< raw range [range units] (U16) and intensity [0, 255] (U8)
  OrganizedCloud truth_xyz;              ///< true hit point of each pixel's ray [m], sensor frame, NaN = no hit;
                                         ///< intensity = exact (unrounded) intensity of the pixel
  std::vector<std::uint32_t> truth_label;  ///< surface label hit by each pixel's ray, 0 = none
  std::vector<double> truth_path_m;      ///< true beam length R = s + t [m] (before noise), NaN = no hit

  // The counters partition the image: pixels = no_hit + standoff + zero + dropout + valid.
  std::size_t no_hit_pixels = 0;         ///< the ray hit nothing
  std::size_t standoff_pixels = 0;       ///< R < r0*delta
  std::size_t zero_pixels = 0;           ///< quantized (or wrapped) to the reserved raw value 0
  std::size_t dropout_pixels = 0;        ///< dropped at random
  std::size_t valid_pixels = 0;          ///< valid readings ...
  std::size_t wrapped_pixels = 0;        ///< ... of which this many wrapped past 2^bits - 1
};

/// Ray-casts scenes through one scanner model. Construction precomputes every pixel's ray and
/// the view cone of each image tile (tens of ms for 512x512); run() then costs only the ray
/// casting, so build one Simulator per model and call run() for every pose.
class Simulator {
public:
  explicit Simulator(const ScannerModel& model);

  const ScannerModel& model() const { return model_; }

  /// Simulates the scene with the sensor at scene.T_world_sensor. Throws ConfigError for bad
  /// options or an invalid scene (see validate(const Scene&, ...)).
  SimResult run(const Scene& scene, const SimOptions& opts = {}) const;
  /// Simulates the scene with the sensor at T_world_sensor (e.g. carried by a robot).
  SimResult run(const Scene& scene, const Eigen::Isometry3d& T_world_sensor, const SimOptions& opts = {}) const;
  /// Same, writing into `out` and reusing its buffers (no allocation when simulating repeatedly).
  void run(const Scene& scene, const Eigen::Isometry3d& T_world_sensor, const SimOptions& opts, SimResult& out) const;

private:
  struct Tile {
    int row0, row1, col0, col1;   ///< pixel range [row0, row1) x [col0, col1)
    Eigen::Vector3d apex;         ///< [m] mean ray origin
    double apex_radius;           ///< [m] every ray origin is within this of apex
    Eigen::Vector3d axis;         ///< unit cone axis
    double half_angle;            ///< [rad] every (sub-)pixel ray is within this of axis
  };
  ScannerModel model_;
  std::vector<PixelRay> rays_;    ///< rows*cols, row-major
  std::vector<Tile> tiles_;
};

/// One-shot simulation with the sensor at scene.T_world_sensor.
SimResult simulate(const Scene& scene, const ScannerModel& model, const SimOptions& opts = {});
/// One-shot simulation with the sensor at T_world_sensor.
SimResult simulate(const Scene& scene, const ScannerModel& model, const Eigen::Isometry3d& T_world_sensor,
                   const SimOptions& opts = {});

}  // namespace rangenav
