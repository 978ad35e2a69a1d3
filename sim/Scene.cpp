#include "sim/Scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Yaml.hpp"
#include "sim/BuiltinScenes.hpp"

namespace rangenav {

std::string toString(ShapeType t) {
  switch (t) {
    case ShapeType::Plane: return "plane";
    case ShapeType::Box: return "box";
    case ShapeType::Sphere: return "sphere";
    case ShapeType::Cylinder: return "cylinder";
    case ShapeType::Disc: return "disc";
  }
  return "?";
}

std::uint32_t SceneObject::labelCount() const {
  switch (type) {
    case ShapeType::Box: return 6;
    case ShapeType::Cylinder: return 3;
    default: return 1;
  }
}

double SceneObject::boundingRadius() const {
  switch (type) {
    case ShapeType::Plane: return std::numeric_limits<double>::infinity();
    case ShapeType::Box: return 0.5 * size_m.norm();
    case ShapeType::Sphere:
    case ShapeType::Disc: return radius_m;
    case ShapeType::Cylinder: return std::hypot(radius_m, 0.5 * length_m);
  }
  return std::numeric_limits<double>::infinity();
}

SceneObject SceneObject::transformed(const Eigen::Isometry3d& T_new_world) const {
  SceneObject o = *this;
  o.T_world_object = T_new_world * T_world_object;
  return o;
}

// ---------------------------------------------------------------------------------------------
// Intersections. Every primitive is solved exactly in closed form.

namespace {

/// Plane n·x = n·p: t = n·(p - o) / n·d.
bool planeT(const Eigen::Vector3d& n, const Eigen::Vector3d& p, const Eigen::Vector3d& o,
            const Eigen::Vector3d& d, double& t) {
  const double denom = n.dot(d);
  if (denom == 0.0) return false;
  t = n.dot(p - o) / denom;
  return t > 0.0 && std::isfinite(t);
}

/// Roots of t^2 + 2 b t + c = 0 in ascending order (numerically stable form).
bool quadraticRoots(double b, double c, double& t0, double& t1) {
  const double disc = b * b - c;
  if (disc < 0.0) return false;
  const double q = -(b + std::copysign(std::sqrt(disc), b));
  if (q == 0.0) {
    t0 = t1 = 0.0;
    return true;
  }
  t0 = q;
  t1 = c / q;
  if (t0 > t1) std::swap(t0, t1);
  return true;
}

bool intersectSphere(const SceneObject& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d, RayHit& hit) {
  const Eigen::Vector3d c = s.T_world_object.translation();
  const Eigen::Vector3d w = o - c;
  double t0, t1;
  if (!quadraticRoots(w.dot(d), w.squaredNorm() - s.radius_m * s.radius_m, t0, t1)) return false;
  const double t = t0 > 0.0 ? t0 : t1;
  if (!(t > 0.0)) return false;
  hit.t = t;
  hit.label = s.id;
  hit.normal = (o + t * d - c).normalized();
  return true;
}

bool intersectPlaneOrDisc(const SceneObject& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d, RayHit& hit) {
  const Eigen::Vector3d n = s.T_world_object.linear().col(2);
  const Eigen::Vector3d p = s.T_world_object.translation();
  double t;
  if (!planeT(n, p, o, d, t)) return false;
  if (s.type == ShapeType::Disc && (o + t * d - p).squaredNorm() > s.radius_m * s.radius_m) return false;
  hit.t = t;
  hit.label = s.id;
  hit.normal = n;
  return true;
}

bool intersectCylinder(const SceneObject& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d, RayHit& hit) {
  const Eigen::Matrix3d R = s.T_world_object.linear();
  const Eigen::Vector3d ol = R.transpose() * (o - s.T_world_object.translation());
  const Eigen::Vector3d dl = R.transpose() * d;
  const double h = 0.5 * s.length_m, r2 = s.radius_m * s.radius_m;
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector3d nl = Eigen::Vector3d::Zero();
  std::uint32_t label = 0;
  // Side: (ox + t dx)^2 + (oy + t dy)^2 = r^2 with |z| <= h.
  const double a = dl.x() * dl.x() + dl.y() * dl.y();
  if (a > 0.0) {
    const double b = (ol.x() * dl.x() + ol.y() * dl.y()) / a;
    const double c = (ol.x() * ol.x() + ol.y() * ol.y() - r2) / a;
    double t0, t1;
    if (quadraticRoots(b, c, t0, t1)) {
      for (double t : {t0, t1}) {
        if (t > 0.0 && t < best && std::fabs(ol.z() + t * dl.z()) <= h) {
          best = t;
          nl = Eigen::Vector3d(ol.x() + t * dl.x(), ol.y() + t * dl.y(), 0.0).normalized();
          label = s.id;
          break;
        }
      }
    }
  }
  // Caps z = +h (label N+1) and z = -h (label N+2).
  if (dl.z() != 0.0) {
    for (int k = 0; k < 2; ++k) {
      const double zc = k == 0 ? h : -h;
      const double t = (zc - ol.z()) / dl.z();
      if (t > 0.0 && t < best) {
        const double x = ol.x() + t * dl.x(), y = ol.y() + t * dl.y();
        if (x * x + y * y <= r2) {
          best = t;
          nl = Eigen::Vector3d(0, 0, k == 0 ? 1.0 : -1.0);
          label = s.id + 1 + static_cast<std::uint32_t>(k);
        }
      }
    }
  }
  if (label == 0) return false;
  hit.t = best;
  hit.label = label;
  hit.normal = R * nl;
  return true;
}

bool intersectBox(const SceneObject& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d, RayHit& hit) {
  const Eigen::Matrix3d R = s.T_world_object.linear();
  const Eigen::Vector3d ol = R.transpose() * (o - s.T_world_object.translation());
  const Eigen::Vector3d dl = R.transpose() * d;
  const Eigen::Vector3d half = 0.5 * s.size_m;
  // Slabs: the ray is inside the box for t in [t_enter, t_exit].
  double t_enter = -std::numeric_limits<double>::infinity(), t_exit = std::numeric_limits<double>::infinity();
  int enter_face = -1, exit_face = -1;  // face index 2*axis + (minus face ? 1 : 0)
  for (int i = 0; i < 3; ++i) {
    if (dl[i] == 0.0) {
      if (std::fabs(ol[i]) > half[i]) return false;
      continue;
    }
    const double t_minus = (-half[i] - ol[i]) / dl[i];  // reaches the -face
    const double t_plus = (half[i] - ol[i]) / dl[i];    // reaches the +face
    const bool forward = dl[i] > 0.0;                   // enters through the -face
    const double tn = forward ? t_minus : t_plus, tf = forward ? t_plus : t_minus;
    if (tn > t_enter) {
      t_enter = tn;
      enter_face = 2 * i + (forward ? 1 : 0);
    }
    if (tf < t_exit) {
      t_exit = tf;
      exit_face = 2 * i + (forward ? 0 : 1);
    }
  }
  if (!(t_enter <= t_exit) || !(t_exit > 0.0)) return false;
  const bool inside = !(t_enter > 0.0);
  const int face = inside ? exit_face : enter_face;
  if (face < 0) return false;
  hit.t = inside ? t_exit : t_enter;
  hit.label = s.id + static_cast<std::uint32_t>(face);
  const int axis = face / 2;
  hit.normal = (face % 2 == 0 ? 1.0 : -1.0) * R.col(axis);
  return true;
}

}  // namespace

bool intersect(const SceneObject& object, const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
               RayHit& hit) {
  bool ok = false;
  switch (object.type) {
    case ShapeType::Plane:
    case ShapeType::Disc: ok = intersectPlaneOrDisc(object, origin, direction, hit); break;
    case ShapeType::Sphere: ok = intersectSphere(object, origin, direction, hit); break;
    case ShapeType::Cylinder: ok = intersectCylinder(object, origin, direction, hit); break;
    case ShapeType::Box: ok = intersectBox(object, origin, direction, hit); break;
  }
  if (ok) hit.reflectance = object.reflectance;
  return ok;
}

bool castRay(const std::vector<SceneObject>& objects, const Eigen::Vector3d& origin,
             const Eigen::Vector3d& direction, RayHit& hit) {
  bool any = false;
  RayHit h;
  for (const auto& obj : objects) {
    if (intersect(obj, origin, direction, h) && (!any || h.t < hit.t)) {
      hit = h;
      any = true;
    }
  }
  return any;
}

// ---------------------------------------------------------------------------------------------
// Scene

std::vector<std::pair<std::uint32_t, Plane>> Scene::planarSurfacesInSensorFrame() const {
  return planarSurfacesInSensorFrame(T_world_sensor);
}

std::vector<std::pair<std::uint32_t, Plane>> Scene::planarSurfacesInSensorFrame(
    const Eigen::Isometry3d& T_ws) const {
  const Eigen::Isometry3d T_sensor_world = T_ws.inverse();
  std::vector<std::pair<std::uint32_t, Plane>> out;
  auto add = [&](std::uint32_t label, const Eigen::Vector3d& n, const Eigen::Vector3d& p) {
    Plane pl;
    pl.normal = n.normalized();
    pl.d = pl.normal.dot(p);
    out.emplace_back(label, pl);
  };
  for (const auto& world_obj : objects) {
    const SceneObject o = world_obj.transformed(T_sensor_world);
    const Eigen::Matrix3d R = o.T_world_object.linear();
    const Eigen::Vector3d c = o.T_world_object.translation();
    switch (o.type) {
      case ShapeType::Plane:
      case ShapeType::Disc: add(o.id, R.col(2), c); break;
      case ShapeType::Box:
        for (int i = 0; i < 3; ++i) {
          add(o.id + 2 * i, R.col(i), c + 0.5 * o.size_m[i] * R.col(i));
          add(o.id + 2 * i + 1, -R.col(i), c - 0.5 * o.size_m[i] * R.col(i));
        }
        break;
      case ShapeType::Cylinder:
        add(o.id + 1, R.col(2), c + 0.5 * o.length_m * R.col(2));
        add(o.id + 2, -R.col(2), c - 0.5 * o.length_m * R.col(2));
        break;
      case ShapeType::Sphere: break;
    }
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  return out;
}

const SceneObject* Scene::objectOfLabel(std::uint32_t label) const {
  for (const auto& o : objects)
    if (label >= o.id && label <= o.lastLabel()) return &o;
  return nullptr;
}

bool operator==(const SceneObject& a, const SceneObject& b) {
  return a.type == b.type && a.id == b.id && a.reflectance == b.reflectance &&
         a.T_world_object.matrix() == b.T_world_object.matrix() && a.size_m == b.size_m &&
         a.radius_m == b.radius_m && a.length_m == b.length_m && a.line == b.line;
}

bool operator==(const Scene& a, const Scene& b) {
  return a.name == b.name && a.T_world_sensor.matrix() == b.T_world_sensor.matrix() && a.objects == b.objects;
}

Eigen::Matrix3d rotationFromRpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

namespace {

std::string objectPlace(const std::string& where, const SceneObject& o) {
  return o.line > 0 ? where + ":" + std::to_string(o.line) : where;
}

std::string labelRange(const SceneObject& o) {
  return o.labelCount() == 1 ? std::to_string(o.id) : std::to_string(o.id) + ".." + std::to_string(o.lastLabel());
}

}  // namespace

void validate(const Scene& scene, const std::string& where) {
  if (scene.objects.empty()) throw ConfigError(where + ": key 'objects': the scene has no objects");
  if (!scene.T_world_sensor.matrix().allFinite()) throw ConfigError(where + ": key 'sensor': pose is not finite");
  for (const auto& o : scene.objects) {
    const std::string at = objectPlace(where, o) + ": " + toString(o.type) + " " + std::to_string(o.id);
    if (o.id < 1) throw ConfigError(at + ": key 'id' must be >= 1");
    if (!(o.reflectance >= 0.0 && o.reflectance <= 1.0))
      throw ConfigError(at + ": key 'reflectance' must be in [0, 1], got " + std::to_string(o.reflectance));
    if (!o.T_world_object.matrix().allFinite()) throw ConfigError(at + ": pose is not finite");
    const bool needs_radius = o.type == ShapeType::Sphere || o.type == ShapeType::Cylinder || o.type == ShapeType::Disc;
    if (needs_radius && !(o.radius_m > 0.0 && std::isfinite(o.radius_m)))
      throw ConfigError(at + ": key 'radius_m' must be > 0, got " + std::to_string(o.radius_m));
    if (o.type == ShapeType::Cylinder && !(o.length_m > 0.0 && std::isfinite(o.length_m)))
      throw ConfigError(at + ": key 'length_m' must be > 0, got " + std::to_string(o.length_m));
    if (o.type == ShapeType::Box && !(o.size_m.minCoeff() > 0.0 && o.size_m.allFinite()))
      throw ConfigError(at + ": key 'size_m' must be three lengths > 0");
  }
  std::vector<const SceneObject*> sorted;
  for (const auto& o : scene.objects) sorted.push_back(&o);
  std::sort(sorted.begin(), sorted.end(), [](const SceneObject* a, const SceneObject* b) { return a->id < b->id; });
  for (std::size_t i = 1; i < sorted.size(); ++i) {
    const SceneObject& prev = *sorted[i - 1];
    const SceneObject& cur = *sorted[i];
    if (cur.id <= prev.lastLabel()) {
      // Name the object that comes later in the file.
      const bool cur_later = cur.line >= prev.line;
      const SceneObject& late = cur_later ? cur : prev;
      const SceneObject& early = cur_later ? prev : cur;
      throw ConfigError(objectPlace(where, late) + ": key 'id': labels " + labelRange(late) + " of this " +
                        toString(late.type) + " overlap labels " + labelRange(early) + " of the " +
                        toString(early.type) + (early.line > 0 ? " at line " + std::to_string(early.line) : "") +
                        " (a box uses ids N..N+5, a cylinder N..N+2)");
    }
  }
}

// ---------------------------------------------------------------------------------------------
// YAML

namespace {

Eigen::Vector3d vec(const std::array<double, 3>& a) { return Eigen::Vector3d(a[0], a[1], a[2]); }

Eigen::Vector3d direction(const YamlMap& m, const std::string& key) {
  const Eigen::Vector3d v = vec(m.getVec3(key));
  if (!(v.norm() > 1e-12)) throw ConfigError(m.place(key) + ": must be a non-zero vector, got [0, 0, 0]");
  return v.normalized();
}

double positive(const YamlMap& m, const std::string& key) {
  const double v = m.getDouble(key);
  if (!(v > 0.0)) throw ConfigError(m.place(key) + ": must be > 0, got " + std::to_string(v));
  return v;
}

/// A frame whose z axis is along the unit vector z.
Eigen::Matrix3d frameWithZ(const Eigen::Vector3d& z) {
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), z).toRotationMatrix();
}

Eigen::Matrix3d rpyDeg(const std::array<double, 3>& a) {
  return rotationFromRpy(deg2rad(a[0]), deg2rad(a[1]), deg2rad(a[2]));
}

SceneObject parseObject(const YAML::Node& node, const std::string& where) {
  const YamlMap m(node, where);
  SceneObject o;
  o.line = node.Mark().line >= 0 ? node.Mark().line + 1 : 0;
  const std::string type = m.getString("type");
  const int id = m.getInt("id");
  if (id < 1) throw ConfigError(m.place("id") + ": must be an integer >= 1, got " + std::to_string(id));
  o.id = static_cast<std::uint32_t>(id);
  o.reflectance = m.getDouble("reflectance");
  if (!(o.reflectance >= 0.0 && o.reflectance <= 1.0))
    throw ConfigError(m.place("reflectance") + ": must be in [0, 1], got " + std::to_string(o.reflectance));
  if (type == "plane") {
    o.type = ShapeType::Plane;
    o.T_world_object.translation() = vec(m.getVec3("point_m"));
    o.T_world_object.linear() = frameWithZ(direction(m, "normal"));
  } else if (type == "box") {
    o.type = ShapeType::Box;
    o.T_world_object.translation() = vec(m.getVec3("center_m"));
    o.size_m = vec(m.getVec3("size_m"));
    if (!(o.size_m.minCoeff() > 0.0))
      throw ConfigError(m.place("size_m") + ": every edge length must be > 0");
    o.T_world_object.linear() = rpyDeg(m.getVec3("rpy_deg", {0.0, 0.0, 0.0}));
  } else if (type == "sphere") {
    o.type = ShapeType::Sphere;
    o.T_world_object.translation() = vec(m.getVec3("center_m"));
    o.radius_m = positive(m, "radius_m");
  } else if (type == "cylinder") {
    o.type = ShapeType::Cylinder;
    o.T_world_object.translation() = vec(m.getVec3("center_m"));
    o.T_world_object.linear() = frameWithZ(direction(m, "axis"));
    o.radius_m = positive(m, "radius_m");
    o.length_m = positive(m, "length_m");
  } else if (type == "disc") {
    o.type = ShapeType::Disc;
    o.T_world_object.translation() = vec(m.getVec3("center_m"));
    o.T_world_object.linear() = frameWithZ(direction(m, "normal"));
    o.radius_m = positive(m, "radius_m");
  } else {
    throw ConfigError(m.place("type") + ": unknown type '" + type +
                      "' (expected plane, box, sphere, cylinder or disc)");
  }
  m.finish();
  return o;
}

}  // namespace

Scene parseSceneYaml(const std::string& text, const std::string& where) {
  const YAML::Node root = loadYamlString(text, where);
  if (!root || root.IsNull()) throw ConfigError(where + ": empty scene file");
  const YamlMap top(root, where);
  Scene scene;
  scene.name = top.getString("name");
  if (top.has("sensor")) {
    const YamlMap s(top.getNode("sensor"), where);
    scene.T_world_sensor.translation() = vec(s.getVec3("position_m", {0.0, 0.0, 0.0}));
    scene.T_world_sensor.linear() = rpyDeg(s.getVec3("rpy_deg", {0.0, 0.0, 0.0}));
    s.finish();
  }
  const YAML::Node objects = top.getNode("objects");
  if (!objects.IsSequence() || objects.size() == 0)
    throw ConfigError(top.place("objects") + ": expected a non-empty list of objects");
  for (const auto& node : objects) scene.objects.push_back(parseObject(node, where));
  top.finish();
  validate(scene, where);
  return scene;
}

Scene loadSceneFile(const std::string& path) { return parseSceneYaml(readFile(path), path); }

std::vector<std::string> builtinSceneNames() {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < sim_detail::kBuiltinSceneCount; ++i) names.emplace_back(sim_detail::kBuiltinScenes[i].name);
  return names;
}

bool isBuiltinScene(const std::string& name) {
  for (std::size_t i = 0; i < sim_detail::kBuiltinSceneCount; ++i)
    if (name == sim_detail::kBuiltinScenes[i].name) return true;
  return false;
}

namespace {
const sim_detail::BuiltinSceneText& builtin(const std::string& name) {
  for (std::size_t i = 0; i < sim_detail::kBuiltinSceneCount; ++i)
    if (name == sim_detail::kBuiltinScenes[i].name) return sim_detail::kBuiltinScenes[i];
  std::string known;
  for (const auto& n : builtinSceneNames()) known += (known.empty() ? "" : ", ") + n;
  throw ConfigError("unknown built-in scene '" + name + "' (known: " + known + ", flat-target:<distance_m>)");
}
}  // namespace

std::string builtinSceneYaml(const std::string& name) { return builtin(name).text; }

Scene flatTargetScene(double distance_m) {
  if (!(distance_m > 0.0) || !std::isfinite(distance_m))
    throw ConfigError("flat-target: distance_m must be a finite number > 0, got " + std::to_string(distance_m));
  const auto& b = builtin("flat-target");
  Scene s = parseSceneYaml(b.text, b.file);
  if (s.objects.size() != 1 || s.objects[0].type != ShapeType::Plane)
    throw ConfigError(std::string(b.file) + ": the flat-target scene must hold exactly one plane");
  s.objects[0].T_world_object.translation() = s.T_world_sensor * Eigen::Vector3d(0.0, 0.0, distance_m);
  return s;
}

Scene loadScene(const std::string& path_or_builtin) {
  if (isBuiltinScene(path_or_builtin)) {
    const auto& b = builtin(path_or_builtin);
    return parseSceneYaml(b.text, b.file);
  }
  const std::string prefix = "flat-target:";
  if (path_or_builtin.compare(0, prefix.size(), prefix) == 0) {
    const std::string num = path_or_builtin.substr(prefix.size());
    std::istringstream in(num);
    double d = 0.0;
    in >> d;
    if (num.empty() || in.fail() || !in.eof())
      throw ConfigError("scene '" + path_or_builtin + "': expected flat-target:<distance_m> with a number, got '" +
                        num + "'");
    return flatTargetScene(d);
  }
  return loadSceneFile(path_or_builtin);
}

}  // namespace rangenav
