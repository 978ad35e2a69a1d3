#include "sim/Simulator.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <random>
#include <thread>

#include "core/Error.hpp"

namespace rangenav {

void validate(const SimOptions& o) {
  const std::string w = "simulation options: key ";
  if (!(o.noise_m >= 0.0) || !std::isfinite(o.noise_m))
    throw ConfigError(w + "'noise_m' must be a finite number >= 0, got " + std::to_string(o.noise_m));
  if (!(o.dropout >= 0.0 && o.dropout <= 1.0))
    throw ConfigError(w + "'dropout' must be in [0, 1], got " + std::to_string(o.dropout));
  if (o.intensity_supersample < 1 || o.intensity_supersample > 64)
    throw ConfigError(w + "'intensity_supersample' must be in [1, 64], got " + std::to_string(o.intensity_supersample));
  if (o.threads < 1 || o.threads > 256)
    throw ConfigError(w + "'threads' must be in [1, 256], got " + std::to_string(o.threads));
}

namespace {

constexpr int kTile = 16;  // [px] culling tile edge

double angleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  // atan2 form: accurate for small angles, unlike acos of the dot product.
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

/// The scene's objects in the sensor frame, ready for casting.
struct Prepared {
  std::vector<SceneObject> objects;
  std::vector<Eigen::Vector3d> centre;  // [m] bounding sphere centre
  std::vector<double> radius;           // [m] bounding sphere radius (inf for planes)
};

/// Nearest hit over the candidate objects.
bool castCandidates(const Prepared& p, const std::vector<int>& cand, const Eigen::Vector3d& o,
                    const Eigen::Vector3d& d, RayHit& best) {
  bool any = false;
  RayHit h;
  for (int i : cand) {
    const SceneObject& obj = p.objects[static_cast<std::size_t>(i)];
    if (std::isfinite(p.radius[static_cast<std::size_t>(i)])) {
      // Bounding-sphere rejection: the sphere is missed, behind the ray or beyond the best hit.
      const Eigen::Vector3d w = p.centre[static_cast<std::size_t>(i)] - o;
      const double tc = w.dot(d);
      const double r = p.radius[static_cast<std::size_t>(i)];
      if (w.squaredNorm() - tc * tc > r * r) continue;
      if (tc + r <= 0.0) continue;
      if (any && tc - r > best.t) continue;
    }
    if (intersect(obj, o, d, h) && (!any || h.t < best.t)) {
      best = h;
      any = true;
    }
  }
  return any;
}

double intensityOf(const RayHit& h, const Eigen::Vector3d& d) {
  return 255.0 * h.reflectance * std::fabs(h.normal.dot(d));
}

}  // namespace

Simulator::Simulator(const ScannerModel& model) : model_(model) {
  const int rows = model_.params().rows, cols = model_.params().cols;
  rays_.resize(static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols));
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) rays_[static_cast<std::size_t>(r) * cols + c] = model_.ray(r, c);

  // View cone of each tile: around the tile's pixel rays, widened by one pixel's angular pitch
  // (the largest at the tile's corners) so that it also covers the sub-pixel rays, which lie
  // within half a pixel in row and column (at most 0.71 pitch) of a pixel ray.
  auto rayAt = [&](int r, int c) -> const PixelRay& { return rays_[static_cast<std::size_t>(r) * cols + c]; };
  // Angular pitch [rad] and exit-point pitch [m] between a pixel and its neighbours.
  auto pitchAt = [&](int r, int c, double& angle, double& shift) {
    const int rn = r + 1 < rows ? r + 1 : r - 1, cn = c + 1 < cols ? c + 1 : c - 1;
    angle = std::max(angle, std::max(angleBetween(rayAt(r, c).direction, rayAt(rn, c).direction),
                                     angleBetween(rayAt(r, c).direction, rayAt(r, cn).direction)));
    shift = std::max(shift, std::max((rayAt(r, c).origin - rayAt(rn, c).origin).norm(),
                                     (rayAt(r, c).origin - rayAt(r, cn).origin).norm()));
  };
  for (int r0 = 0; r0 < rows; r0 += kTile) {
    for (int c0 = 0; c0 < cols; c0 += kTile) {
      Tile t;
      t.row0 = r0;
      t.col0 = c0;
      t.row1 = std::min(rows, r0 + kTile);
      t.col1 = std::min(cols, c0 + kTile);
      Eigen::Vector3d axis = Eigen::Vector3d::Zero(), apex = Eigen::Vector3d::Zero();
      for (int r = t.row0; r < t.row1; ++r) {
        for (int c = t.col0; c < t.col1; ++c) {
          axis += rayAt(r, c).direction;
          apex += rayAt(r, c).origin;
        }
      }
      t.axis = axis.normalized();
      t.apex = apex / static_cast<double>((t.row1 - t.row0) * (t.col1 - t.col0));
      t.half_angle = 0.0;
      t.apex_radius = 0.0;
      for (int r = t.row0; r < t.row1; ++r) {
        for (int c = t.col0; c < t.col1; ++c) {
          t.half_angle = std::max(t.half_angle, angleBetween(t.axis, rayAt(r, c).direction));
          t.apex_radius = std::max(t.apex_radius, (rayAt(r, c).origin - t.apex).norm());
        }
      }
      double pitch = 0.0, shift = 0.0;
      for (int r : {t.row0, t.row1 - 1})
        for (int c : {t.col0, t.col1 - 1}) pitchAt(r, c, pitch, shift);
      // The sub-pixel rays' directions are within 0.71 pitch of a pixel ray's, and their exit
      // points within 0.71 shift of its exit point: one full pitch / shift covers both with slack.
      t.half_angle += pitch + 1e-9;
      t.apex_radius += shift + 1e-9;
      tiles_.push_back(t);
    }
  }
}

SimResult Simulator::run(const Scene& scene, const SimOptions& opts) const {
  SimResult res;
  run(scene, scene.T_world_sensor, opts, res);
  return res;
}

SimResult Simulator::run(const Scene& scene, const Eigen::Isometry3d& T_world_sensor, const SimOptions& opts) const {
  SimResult res;
  run(scene, T_world_sensor, opts, res);
  return res;
}

void Simulator::run(const Scene& scene, const Eigen::Isometry3d& T_world_sensor, const SimOptions& opts,
                    SimResult& res) const {
  validate(opts);
  validate(scene, "scene '" + scene.name + "'");  // scenes built in code get the file's checks too
  if (!T_world_sensor.matrix().allFinite()) throw InputError("simulate: T_world_sensor is not finite");
  const ScannerParams& P = model_.params();
  const int rows = P.rows, cols = P.cols;
  const std::size_t n = rays_.size();

  // Objects in the sensor frame (world -> sensor transform applied once per object).
  const Eigen::Isometry3d T_sensor_world = T_world_sensor.inverse();
  Prepared prep;
  for (const auto& o : scene.objects) {
    prep.objects.push_back(o.transformed(T_sensor_world));
    prep.centre.push_back(prep.objects.back().T_world_object.translation());
    prep.radius.push_back(o.boundingRadius());
  }

  // Output buffers (reused when `res` already has the right size).
  res.image.rows = rows;
  res.image.cols = cols;
  res.image.range.assign(n, 0.0);
  res.image.valid.assign(n, 0);
  res.image.intensity.assign(n, 0.0);
  res.image.range_type = SampleType::U16;
  res.image.intensity_type = SampleType::U8;
  res.truth_xyz.rows = rows;
  res.truth_xyz.cols = cols;
  const float nanf = std::numeric_limits<float>::quiet_NaN();
  res.truth_xyz.points.assign(n, CloudPoint{nanf, nanf, nanf, nanf});
  res.truth_label.assign(n, 0);
  res.truth_path_m.assign(n, std::numeric_limits<double>::quiet_NaN());
  res.no_hit_pixels = res.standoff_pixels = res.zero_pixels = res.dropout_pixels = 0;
  res.valid_pixels = res.wrapped_pixels = 0;

  // Per-pixel ray casting into the truth buffers (tiles are independent, so threads only split
  // the work). The exact intensity goes to image.intensity for now.
  const int k = opts.intensity_supersample;
  auto castTile = [&](const Tile& tile) {
    std::vector<int> cand;
    for (std::size_t i = 0; i < prep.objects.size(); ++i) {
      const double rho = prep.radius[i];
      bool keep = true;
      if (opts.cull && std::isfinite(rho)) {
        const Eigen::Vector3d v = prep.centre[i] - tile.apex;
        const double L = v.norm(), rr = rho + tile.apex_radius;
        if (L > rr) keep = angleBetween(tile.axis, v) - tile.half_angle <= std::asin(rr / L);
      }
      if (keep) cand.push_back(static_cast<int>(i));
    }
    RayHit h;
    for (int r = tile.row0; r < tile.row1; ++r) {
      for (int c = tile.col0; c < tile.col1; ++c) {
        const std::size_t idx = static_cast<std::size_t>(r) * cols + c;
        const PixelRay& ray = rays_[idx];
        double inten = 0.0;
        if (castCandidates(prep, cand, ray.origin, ray.direction, h)) {
          const Eigen::Vector3d p = ray.origin + h.t * ray.direction;
          inten = intensityOf(h, ray.direction);
          res.truth_label[idx] = h.label;
          res.truth_path_m[idx] = ray.internal_path_m + h.t;
          res.truth_xyz.points[idx] = CloudPoint{float(p.x()), float(p.y()), float(p.z()), 0.0f};
        }
        if (k > 1) {
          double sum = 0.0;
          for (int i = 0; i < k; ++i) {
            for (int j = 0; j < k; ++j) {
              const PixelRay sub = model_.ray(r + (i + 0.5) / k - 0.5, c + (j + 0.5) / k - 0.5);
              if (castCandidates(prep, cand, sub.origin, sub.direction, h)) sum += intensityOf(h, sub.direction);
            }
          }
          inten = sum / (k * k);
        }
        res.image.intensity[idx] = inten;
        if (res.truth_label[idx] != 0) res.truth_xyz.points[idx].intensity = float(inten);
      }
    }
  };
  const int threads = std::min<int>(opts.threads, static_cast<int>(tiles_.size()));
  if (threads <= 1) {
    for (const auto& t : tiles_) castTile(t);
  } else {
    std::atomic<std::size_t> next{0};
    std::vector<std::thread> pool;
    for (int w = 0; w < threads; ++w)
      pool.emplace_back([&] {
        for (std::size_t i = next++; i < tiles_.size(); i = next++) castTile(tiles_[i]);
      });
    for (auto& th : pool) th.join();
  }

  // Readings, in row-major pixel order so the random stream is fixed by the seed.
  std::mt19937_64 rng(opts.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double delta = P.range_unit_m, r0 = P.standoff_units;
  const double standoff_m = P.standoffDistance(), max_units = P.maxRangeUnits();
  const double modulus = P.ambiguityUnits();
  for (std::size_t i = 0; i < n; ++i) {
    // Drawn for every pixel (when enabled), so the stream does not depend on the scene.
    const double z = opts.noise_m > 0.0 ? gauss(rng) : 0.0;
    const double u = opts.dropout > 0.0 ? uniform(rng) : 1.0;
    const double inten = res.image.intensity[i];
    res.image.intensity[i] = 0.0;
    if (res.truth_label[i] == 0) {
      ++res.no_hit_pixels;
      continue;
    }
    const double R = res.truth_path_m[i] + opts.noise_m * z;
    if (R < standoff_m) {
      ++res.standoff_pixels;
      continue;
    }
    double r = std::round(R / delta - r0);
    const bool wrapped = r > max_units;
    if (wrapped) r = std::fmod(r, modulus);
    if (r == 0.0) {
      ++res.zero_pixels;
      continue;
    }
    if (u < opts.dropout) {
      ++res.dropout_pixels;
      continue;
    }
    ++res.valid_pixels;
    if (wrapped) ++res.wrapped_pixels;
    res.image.range[i] = r;
    res.image.valid[i] = 1;
    res.image.intensity[i] = std::min(255.0, std::round(inten));
  }
}

SimResult simulate(const Scene& scene, const ScannerModel& model, const SimOptions& opts) {
  return Simulator(model).run(scene, scene.T_world_sensor, opts);
}

SimResult simulate(const Scene& scene, const ScannerModel& model, const Eigen::Isometry3d& T_world_sensor,
                   const SimOptions& opts) {
  return Simulator(model).run(scene, T_world_sensor, opts);
}

}  // namespace rangenav
