#pragma once
/// \file Robot.hpp
/// The simulated robot of the closed loop (issue 5 part 5): a disc that drives and turns in place,
/// carrying a range camera (any ScannerModel) at a height with a downward tilt, HERMIES-III-like
/// (paper Fig. 3): the camera's ground footprint begins some distance ahead of the robot, and that
/// near edge, measured from the robot centre, is the sensor footprint radius R_blind.
///
/// Frames (world z up, x/y on the ground):
/// - robot frame: x forward, y left, z up; T_world_robot from the pose (x, y, yaw).
/// - sensor frame (ScannerModel): x along the nodding-mirror axis (left), y up, z out of the
///   scanner. Mounted `mount_forward_m` ahead of the robot centre at `mount_height_m` above the
///   floor, its z axis tilted `tilt_deg` below the horizontal.
///
/// Robot YAML (configs/robots/hermies.yaml; every key optional, units in the names):
///   radius_m, speed_m_s, turn_rate_deg_s, height_m, band_z_min_m, mount_height_m,
///   mount_forward_m, tilt_deg, model (model YAML path, relative to the robot file, or profile),
///   image_rows, image_cols, fuse_range_m, scan_interval_m, noise_m
#include <Eigen/Geometry>

#include <string>

#include "camera/ScannerModel.hpp"

namespace rangenav {

struct RobotConfig {
  double radius_m = 0.4;           ///< [m] ρ, the disc radius
  double speed_m_s = 0.3;          ///< [m/s] driving speed
  double turn_rate_rad_s = 0.5;    ///< [rad/s] turning in place
  double height_m = 1.0;           ///< [m] top of the robot's height band (obstacles below count)
  double band_z_min_m = 0.1;       ///< [m] bottom of the height band: lower bumps are floor
  double mount_height_m = 1.5;     ///< [m] camera (scanner frame origin) above the floor
  double mount_forward_m = 0.2;    ///< [m] camera ahead of the robot centre
  double tilt_rad = 0.5235987755982988;  ///< [rad] downward tilt of the camera's z axis (30 deg)
  std::string model = "perceptron5000-paper";  ///< model YAML path or built-in profile
  int image_rows = 128;            ///< navigation image rows (same FOV as the model; 0: the model's)
  int image_cols = 160;            ///< navigation image columns (0: the model's)
  double fuse_range_m = 3.6;       ///< [m] beams longer than this are carved up to it, no hit
                                   ///< (keeps the floor sampled densely enough for the grid)
  double scan_interval_m = 0.5;    ///< [m] the optimistic/conservative planners image after this much driving
  double noise_m = 0.002;          ///< [m] range noise of the simulated camera
};

/// Throws ConfigError naming `where` and the key when a value is out of range.
void validate(const RobotConfig& r, const std::string& where);

/// Parses robot YAML text (`where` names the file; a relative `model` path is resolved against
/// `base_dir`). Unknown keys are ConfigErrors naming file:line.
RobotConfig parseRobotYaml(const std::string& text, const std::string& where, const std::string& base_dir = "");
/// Loads a robot YAML file.
RobotConfig loadRobotFile(const std::string& path);

/// The camera model the robot carries: the model's parameters with rows/cols replaced by
/// image_rows/image_cols (FOV unchanged).
ScannerParams robotCameraParams(const RobotConfig& r);

/// T_robot_sensor: the camera mount.
Eigen::Isometry3d robotSensorMount(const RobotConfig& r);
/// T_world_robot of a pose on the floor.
Eigen::Isometry3d robotPose(const Eigen::Vector2d& xy_m, double yaw_rad);

/// The camera's footprint on a flat floor (z = 0), from the model's pixel rays and the mount.
struct SensorFootprint {
  double blind_radius_m = 0.0;   ///< [m] R_blind: nearest sensed floor point, horizontal distance from the robot centre
  double far_radius_m = 0.0;     ///< [m] farthest sensed floor point (within the ambiguity interval)
  double fov_half_rad = 0.0;     ///< [rad] half the horizontal field of view (H/2)
  bool standoff_limited = false; ///< the near edge is set by the standoff (not by the lowest ray)
};

/// Casts every pixel ray of `camera` (mounted by `T_robot_sensor`) onto the floor and keeps the
/// hits whose beam length R = s + t lies in [r0·δ, max path length]. R_blind is the least
/// horizontal distance of those hits from the robot centre. Throws DegenerateError when no ray
/// reaches the floor, and ConfigError when a ray reaches the floor beyond the ambiguity interval
/// (such a floor would wrap to false near ranges; tilt the camera further down).
SensorFootprint sensorFootprint(const ScannerModel& camera, const Eigen::Isometry3d& T_robot_sensor);

}  // namespace rangenav
