#pragma once
/// \file Scene.hpp
/// Scenes for the scanner simulator: analytic primitives with ground-truth surface labels.
///
/// Scene YAML (a public format; see also docs/scenes.md):
///
///     name: calibration-room        # required, a string
///     sensor:                       # optional: T_world_sensor, the scanner frame in the world
///       position_m: [0, 0, 0]       # [m], default [0, 0, 0]
///       rpy_deg: [0, 0, 0]          # [deg], default [0, 0, 0]; R = Rz(rpy[2]) * Ry(rpy[1]) * Rx(rpy[0])
///     objects:                      # required, a non-empty list
///       - {type: plane,    id: 1,  reflectance: 0.5, point_m: [0, -1.2, 0], normal: [0, 1, 0]}
///       - {type: box,      id: 10, reflectance: 0.6, center_m: [x, y, z], size_m: [sx, sy, sz], rpy_deg: [r, p, y]}
///       - {type: sphere,   id: 20, reflectance: 0.5, center_m: [x, y, z], radius_m: 0.3}
///       - {type: cylinder, id: 30, reflectance: 0.5, center_m: [x, y, z], axis: [0, 1, 0], radius_m: 0.2, length_m: 1.0}
///       - {type: disc,     id: 40, reflectance: 0.95, center_m: [x, y, z], normal: [0, 0, 1], radius_m: 0.02}
///
/// - Scanner frame: x along the nodding-mirror axis, y up, z out of the scanner. The world frame is
///   whatever the scene uses; the built-in scenes use the scanner's convention (y up), so with
///   T_world_sensor = identity the scanner looks along +z, and rpy_deg[0] > 0 tilts the view down.
/// - A plane is infinite and two-sided; a disc is a two-sided flat circle; a cylinder is capped.
///   A box is centred at center_m with edges size_m along its own axes, rotated by rpy_deg
///   (same convention as the sensor; default [0, 0, 0]). `normal` and `axis` need not be unit.
/// - Surface labels (ground truth): a box with id N labels its faces N..N+5 (+x, -x, +y, -y, +z, -z
///   of the box frame); a cylinder labels its side N, the cap at +axis N+1 and the cap at -axis N+2;
///   every other object is N. Label 0 means "no surface".
/// - reflectance in [0, 1] (required); id >= 1 (required); label ranges may not overlap.
/// - Unknown keys or types, missing keys, radius/length/size <= 0, zero normal or axis, reflectance
///   outside [0, 1] and overlapping labels are ConfigErrors naming file:line and key.
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/Geometry.hpp"

namespace rangenav {

enum class ShapeType { Plane, Box, Sphere, Cylinder, Disc };

std::string toString(ShapeType t);

/// One analytic primitive. Geometry is held in the object's own frame T_world_object:
/// origin at point_m / center_m; z axis along the normal (plane, disc) or the axis (cylinder);
/// for a box the rotation is rpy_deg and the edges are along the frame's axes.
struct SceneObject {
  ShapeType type = ShapeType::Plane;
  std::uint32_t id = 1;                                          ///< first surface label
  double reflectance = 0.5;                                      ///< [0, 1]
  Eigen::Isometry3d T_world_object = Eigen::Isometry3d::Identity();
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();             ///< box edge lengths along its x, y, z [m]
  double radius_m = 0.0;                                         ///< sphere, cylinder, disc [m]
  double length_m = 0.0;                                         ///< cylinder length along its axis [m]
  int line = 0;                                                  ///< 1-based YAML line (0 if not from YAML)

  /// How many labels the object uses (box 6, cylinder 3, others 1).
  std::uint32_t labelCount() const;
  std::uint32_t lastLabel() const { return id + labelCount() - 1; }
  /// Radius of a sphere around T_world_object's origin that encloses the object [m];
  /// infinity for planes.
  double boundingRadius() const;
  /// The same object posed by T_new_world: T_new_object = T_new_world * T_world_object.
  SceneObject transformed(const Eigen::Isometry3d& T_new_world) const;
};

/// A ray-object intersection.
struct RayHit {
  double t = 0.0;                                   ///< [m] distance along the unit direction
  std::uint32_t label = 0;                          ///< surface label (see the file comment)
  Eigen::Vector3d normal = Eigen::Vector3d::Zero(); ///< unit surface normal at the hit (orientation arbitrary)
  double reflectance = 0.0;                         ///< of the object hit
};

/// Nearest intersection with t > 0 of the ray origin + t*direction (unit direction, same frame
/// as the object's T_world_object) with the object. Returns false when there is none.
bool intersect(const SceneObject& object, const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
               RayHit& hit);
/// Nearest intersection over all objects (brute force).
bool castRay(const std::vector<SceneObject>& objects, const Eigen::Vector3d& origin,
             const Eigen::Vector3d& direction, RayHit& hit);

struct Scene {
  std::string name;
  Eigen::Isometry3d T_world_sensor = Eigen::Isometry3d::Identity();  ///< the scanner frame in the world
  std::vector<SceneObject> objects;                                  ///< world frame

  /// Every planar surface (planes, box faces, discs, cylinder caps) with its label, as a Plane in
  /// the SENSOR frame of T_world_sensor. Box faces and caps have outward normals; planes and discs
  /// keep the normal given in the YAML. Sorted by label.
  std::vector<std::pair<std::uint32_t, Plane>> planarSurfacesInSensorFrame() const;
  /// Same for another sensor pose.
  std::vector<std::pair<std::uint32_t, Plane>> planarSurfacesInSensorFrame(const Eigen::Isometry3d& T_world_sensor) const;
  /// Object that owns `label`, or nullptr.
  const SceneObject* objectOfLabel(std::uint32_t label) const;
};

/// Exact equality of every field (poses compared element by element).
bool operator==(const SceneObject& a, const SceneObject& b);
bool operator==(const Scene& a, const Scene& b);

/// Throws ConfigError (naming `where` and the objects' lines) if any two label ranges overlap or
/// an object's values are out of range.
void validate(const Scene& scene, const std::string& where);

/// R = Rz(rpy[2]) * Ry(rpy[1]) * Rx(rpy[0]), angles [rad].
Eigen::Matrix3d rotationFromRpy(double roll, double pitch, double yaw);

/// Parses scene YAML text; `where` names its origin (a file) in errors.
Scene parseSceneYaml(const std::string& text, const std::string& where);
/// Loads a scene file.
Scene loadSceneFile(const std::string& path);
/// A file path or a built-in name: "calibration-room", "flat-target", "target-board", or
/// "flat-target:<distance_m>" (flatTargetScene at that distance).
Scene loadScene(const std::string& path_or_builtin);
/// Names of the built-in scenes (their YAML is configs/scenes/<name>.yaml, embedded at build time).
std::vector<std::string> builtinSceneNames();
bool isBuiltinScene(const std::string& name);
/// The embedded YAML text of a built-in scene; throws ConfigError listing the known names.
std::string builtinSceneYaml(const std::string& name);
/// The flat-target scene with its plane perpendicular to the scanner z axis at distance_m [m]
/// (> 0) in front of the scanner; flatTargetScene(2.5) == loadScene("flat-target").
Scene flatTargetScene(double distance_m);

}  // namespace rangenav
