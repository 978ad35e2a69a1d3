#include "navigation/Robot.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "camera/ModelConfig.hpp"
#include "core/Paths.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Geometry.hpp"
#include "core/Yaml.hpp"

namespace rangenav {

namespace {
void require(bool ok, const std::string& where, const char* key, const char* expected) {
  if (!ok) throw ConfigError(where + ": key '" + key + "': expected " + expected);
}
}  // namespace

void validate(const RobotConfig& r, const std::string& where) {
  require(std::isfinite(r.radius_m) && r.radius_m > 0.0, where, "radius_m", "a positive radius");
  require(std::isfinite(r.speed_m_s) && r.speed_m_s > 0.0, where, "speed_m_s", "a positive speed");
  require(std::isfinite(r.turn_rate_rad_s) && r.turn_rate_rad_s > 0.0, where, "turn_rate_deg_s", "a positive rate");
  require(std::isfinite(r.band_z_min_m) && r.band_z_min_m > 0.0, where, "band_z_min_m", "a height above the floor (> 0)");
  require(std::isfinite(r.height_m) && r.height_m > r.band_z_min_m, where, "height_m", "a height above band_z_min_m");
  require(std::isfinite(r.mount_height_m) && r.mount_height_m > 0.0, where, "mount_height_m", "a positive height");
  require(std::isfinite(r.mount_forward_m), where, "mount_forward_m", "a finite offset");
  require(std::isfinite(r.tilt_rad) && r.tilt_rad > 0.0 && r.tilt_rad < deg2rad(90.0), where, "tilt_deg",
          "a downward tilt in (0, 90)");
  require(r.image_rows >= 0 && r.image_rows != 1 && r.image_rows <= 4096, where, "image_rows", "0 or 2..4096");
  require(r.image_cols >= 0 && r.image_cols != 1 && r.image_cols <= 4096, where, "image_cols", "0 or 2..4096");
  require(std::isfinite(r.fuse_range_m) && r.fuse_range_m > 0.0, where, "fuse_range_m", "a positive range");
  require(std::isfinite(r.scan_interval_m) && r.scan_interval_m > 0.0, where, "scan_interval_m", "a positive distance");
  require(std::isfinite(r.noise_m) && r.noise_m >= 0.0, where, "noise_m", "a non-negative sigma");
  require(!r.model.empty(), where, "model", "a model YAML path or profile name");
}

RobotConfig parseRobotYaml(const std::string& text, const std::string& where, const std::string& base_dir) {
  const YAML::Node root = loadYamlString(text, where);
  if (!root.IsMap()) throw ConfigError(where + ": expected a map of robot keys");
  const YamlMap m(root, where);
  RobotConfig r;
  r.radius_m = m.getDouble("radius_m", r.radius_m);
  r.speed_m_s = m.getDouble("speed_m_s", r.speed_m_s);
  r.turn_rate_rad_s = deg2rad(m.getDouble("turn_rate_deg_s", r.turn_rate_rad_s * 180.0 / kPi));
  r.height_m = m.getDouble("height_m", r.height_m);
  r.band_z_min_m = m.getDouble("band_z_min_m", r.band_z_min_m);
  r.mount_height_m = m.getDouble("mount_height_m", r.mount_height_m);
  r.mount_forward_m = m.getDouble("mount_forward_m", r.mount_forward_m);
  r.tilt_rad = deg2rad(m.getDouble("tilt_deg", r.tilt_rad * 180.0 / kPi));
  r.model = m.getString("model", r.model);
  if (!isProfileName(r.model) && !base_dir.empty() && r.model.front() != '/') r.model = base_dir + "/" + r.model;
  r.image_rows = m.getInt("image_rows", r.image_rows);
  r.image_cols = m.getInt("image_cols", r.image_cols);
  r.fuse_range_m = m.getDouble("fuse_range_m", r.fuse_range_m);
  r.scan_interval_m = m.getDouble("scan_interval_m", r.scan_interval_m);
  r.noise_m = m.getDouble("noise_m", r.noise_m);
  m.finish();
  validate(r, where);
  return r;
}

RobotConfig loadRobotFile(const std::string& path) {
  const std::string text = readFile(path);
  return parseRobotYaml(text, path, directoryOf(path));
}

ScannerParams robotCameraParams(const RobotConfig& r) {
  ScannerParams p = loadModel(r.model);
  if (r.image_rows > 0) p.rows = r.image_rows;
  if (r.image_cols > 0) p.cols = r.image_cols;
  validate(p, r.model);
  return p;
}

Eigen::Isometry3d robotSensorMount(const RobotConfig& r) {
  const double c = std::cos(r.tilt_rad), s = std::sin(r.tilt_rad);
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(0, 1, 0);   // sensor x: robot left
  R.col(1) = Eigen::Vector3d(s, 0, c);   // sensor y: up, tilted back
  R.col(2) = Eigen::Vector3d(c, 0, -s);  // sensor z: forward, tilted down
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(r.mount_forward_m, 0.0, r.mount_height_m);
  return T;
}

Eigen::Isometry3d robotPose(const Eigen::Vector2d& xy_m, double yaw_rad) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(xy_m.x(), xy_m.y(), 0.0);
  return T;
}

SensorFootprint sensorFootprint(const ScannerModel& camera, const Eigen::Isometry3d& T_robot_sensor) {
  const ScannerParams& p = camera.params();
  const double r_min = p.standoffDistance(), r_max = p.maxPathLength();
  SensorFootprint f;
  f.blind_radius_m = std::numeric_limits<double>::infinity();
  bool any = false;
  for (int row = 0; row < p.rows; ++row) {
    for (int col = 0; col < p.cols; ++col) {
      const PixelRay ray = camera.ray(row, col);
      const Eigen::Vector3d o = T_robot_sensor * ray.origin;
      const Eigen::Vector3d d = T_robot_sensor.linear() * ray.direction;
      if (!(d.z() < 0.0))
        throw ConfigError("robot camera: pixel (" + std::to_string(row) + ", " + std::to_string(col) +
                          ") looks at or above the horizon; tilt the camera down so that every ray meets the floor");
      const double t = -o.z() / d.z();
      const double R = ray.internal_path_m + t;
      if (R > r_max)
        throw ConfigError("robot camera: pixel (" + std::to_string(row) + ", " + std::to_string(col) +
                          ") meets the floor at a beam length of " + std::to_string(R) +
                          " m, beyond the ambiguity interval (" + std::to_string(r_max) +
                          " m); the range would wrap: tilt the camera down or lower it");
      if (R < r_min) continue;  // nearer than the standoff: no return
      const Eigen::Vector3d hit = o + t * d;
      const double dist = hit.head<2>().norm();
      any = true;
      f.far_radius_m = std::max(f.far_radius_m, dist);
      if (dist < f.blind_radius_m - 1e-12) {
        f.blind_radius_m = dist;
        // The lowest ray sensed bounds the wedge; standoff-limited if a lower ray fell short.
        f.standoff_limited = row + 1 < p.rows && [&] {
          const PixelRay below = camera.ray(row + 1, col);
          const Eigen::Vector3d ob = T_robot_sensor * below.origin, db = T_robot_sensor.linear() * below.direction;
          return below.internal_path_m - ob.z() / db.z() < r_min;
        }();
      }
    }
  }
  if (!any) throw DegenerateError("robot camera: no pixel ray meets the floor beyond the standoff distance");
  f.fov_half_rad = 0.5 * p.h_fov_rad;
  return f;
}

}  // namespace rangenav
