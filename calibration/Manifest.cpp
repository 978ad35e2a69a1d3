#include "calibration/Manifest.hpp"

#include "calibration/Csv.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <map>
#include <set>
#include <sstream>

#include "camera/ModelConfig.hpp"
#include "core/Paths.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Format.hpp"
#include "core/Limits.hpp"
#include "core/Yaml.hpp"

namespace rangenav {

namespace {

// ---------------------------------------------------------------------------------------------
// YAML: strict maps with file:line:column in every message.

std::string placeOf(const std::string& file, const YAML::Node& node) {
  const YAML::Mark m = node.Mark();
  if (m.line < 0) return file;
  return file + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
}

/// A YAML map whose keys are checked against a list of known ones.
class StrictMap {
public:
  StrictMap(const YAML::Node& node, const std::string& file, const std::string& what,
            const std::set<std::string>& known)
      : node_(node), file_(file) {
    if (!node || !node.IsMap()) throw ConfigError(placeOf(file, node) + ": " + what + ": expected a map of keys");
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = yamlKey(file, it->first);  // a list or map key: ConfigError naming the line
      if (!known.count(key)) {
        std::string list;
        for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
        throw ConfigError(placeOf(file, it->first) + ": " + what + ": unknown key '" + key + "' (expected one of: " +
                          list + ")");
      }
    }
  }
  bool has(const std::string& key) const { return static_cast<bool>(node_[key]); }
  YAML::Node get(const std::string& key) const {
    const YAML::Node n = node_[key];
    if (!n) throw ConfigError(placeOf(file_, node_) + ": missing key '" + key + "'");
    return n;
  }
  std::string place(const std::string& key) const { return placeOf(file_, get(key)) + ": key '" + key + "'"; }
  std::string string(const std::string& key) const {
    const YAML::Node n = get(key);
    if (!n.IsScalar() || n.Scalar().empty()) throw ConfigError(place(key) + ": expected a non-empty string");
    return n.Scalar();
  }
  double number(const std::string& key) const {
    const YAML::Node n = get(key);
    double v = 0;
    if (!n.IsScalar() || !parseDouble(n.Scalar(), v))
      throw ConfigError(place(key) + ": expected a finite number, got '" + (n.IsScalar() ? n.Scalar() : "a " + kindOf(n)) + "'");
    return v;
  }
  double number(const std::string& key, double fallback) const { return has(key) ? number(key) : fallback; }
  double positive(const std::string& key, double fallback) const {
    const double v = number(key, fallback);
    if (!(v > 0)) throw ConfigError(place(key) + ": expected a number > 0, got " + std::to_string(v));
    return v;
  }
  int integer(const std::string& key, int fallback, int min_value) const {
    if (!has(key)) return fallback;
    const double v = number(key);
    if (v != std::floor(v) || v < min_value || v > 1e9)
      throw ConfigError(place(key) + ": expected an integer >= " + std::to_string(min_value) + ", got '" +
                        get(key).Scalar() + "'");
    return static_cast<int>(v);
  }
  static bool parseDouble(const std::string& s, double& v) {
    if (s.empty()) return false;
    errno = 0;
    char* end = nullptr;
    v = std::strtod(s.c_str(), &end);
    return end == s.c_str() + s.size() && errno == 0 && std::isfinite(v);
  }
  static std::string kindOf(const YAML::Node& n) {
    if (n.IsMap()) return "map";
    if (n.IsSequence()) return "list";
    if (n.IsNull()) return "null";
    return "scalar";
  }

private:
  YAML::Node node_;
  std::string file_;
};

YAML::Node loadTop(const std::string& text, const std::string& path) {
  YAML::Node n;
  try {
    n = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) +
                      ": YAML syntax error: " + e.msg);
  }
  if (!n || n.IsNull()) throw ConfigError(path + ":1:1: empty manifest");
  return n;
}

std::string resolveModel(const std::string& manifest, const std::string& model) {
  return isProfileName(model) ? model : resolveRelativeTo(manifest, model);
}

// ---------------------------------------------------------------------------------------------
// Writing: the counterpart of the parsers.

/// Shortest decimal text that reads back as exactly `v`.
std::string exactNumber(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

/// `file` relative to the folder of `manifest` when it lies inside it (the inverse of resolveRelativeTo).
std::string relativeTo(const std::string& manifest, const std::string& file) {
  const auto slash = manifest.find_last_of('/');
  if (slash == std::string::npos) return file;
  const std::string dir = manifest.substr(0, slash + 1);
  if (file.size() > dir.size() && file.compare(0, dir.size(), dir) == 0) return file.substr(dir.size());
  if (!file.empty() && file[0] != '/') return "";  // a relative path outside the folder cannot be written relative to it
  return file;
}

std::string pathFor(const std::string& manifest, const std::string& file, const std::string& key) {
  const std::string rel = relativeTo(manifest, file);
  if (rel.empty())
    throw InputError(manifest + ": " + key + ": '" + file + "' is neither absolute nor inside the manifest's folder");
  return rel;
}

std::string modelFor(const std::string& manifest, const std::string& model, const std::string& key) {
  return isProfileName(model) ? model : pathFor(manifest, model, key);
}

std::string commentBlock(const std::string& comment) {
  std::istringstream in(comment);
  std::string line, text;
  while (std::getline(in, line)) text += line.empty() ? "#\n" : "# " + line + "\n";
  return text;
}

YAML::Emitter& number(YAML::Emitter& e, double v) { return e << YAML::Value << exactNumber(v); }

}  // namespace

std::string resolveRelativeTo(const std::string& manifest, const std::string& file) { return resolveBeside(manifest, file); }

// ---------------------------------------------------------------------------------------------

CalibrationManifest parseCalibrationManifest(const std::string& text, const std::string& path) {
  const YAML::Node top = loadTop(text, path);
  const StrictMap m(top, path, "calibration manifest",
                    {"model", "images", "targets", "window_px", "pixel_sigma_px", "survey_sigma_m", "range_sigma_m",
                     "plane_distance_sigma_m", "samples_per_plane", "range_report", "hold"});
  CalibrationManifest out;
  out.path = path;
  out.model = resolveModel(path, m.string("model"));
  out.model_place = m.place("model");
  if (m.has("targets")) {
    out.targets = resolveRelativeTo(path, m.string("targets"));
    out.targets_place = m.place("targets");
  }
  if (m.has("hold")) {
    const YAML::Node h = m.get("hold");
    if (!h.IsSequence()) throw ConfigError(m.place("hold") + ": expected a list of parameter names (H, V, H0, V0, r0, delta, h2, h1, theta, l)");
    for (std::size_t i = 0; i < h.size(); ++i) {
      bool found = false;
      for (RefineParam p : allRefineParams())
        if (h[i].IsScalar() && toString(p) == h[i].Scalar()) {
          if (std::find(out.hold.begin(), out.hold.end(), p) == out.hold.end()) out.hold.push_back(p);
          found = true;
        }
      if (!found)
        throw ConfigError(placeOf(path, h[i]) + ": hold: unknown parameter '" + (h[i].IsScalar() ? h[i].Scalar() : "?") +
                          "' (expected H, V, H0, V0, r0, delta, h2, h1, theta or l)");
    }
  }
  if (m.has("range_report")) out.range_report = resolveRelativeTo(path, m.string("range_report"));
  out.window_px = m.integer("window_px", 7, 1);
  if (out.window_px % 2 == 0) throw ConfigError(m.place("window_px") + ": expected an odd window size");
  out.pixel_sigma_px = m.positive("pixel_sigma_px", out.pixel_sigma_px);
  out.survey_sigma_m = m.positive("survey_sigma_m", out.survey_sigma_m);
  out.range_sigma_m = m.positive("range_sigma_m", out.range_sigma_m);
  out.plane_distance_sigma_m = m.positive("plane_distance_sigma_m", out.plane_distance_sigma_m);
  out.samples_per_plane = m.integer("samples_per_plane", out.samples_per_plane, 10);
  if (m.has("images")) {
    const YAML::Node list = m.get("images");
    if (!list.IsSequence())
      throw ConfigError(m.place("images") + ": expected a list of {file: F, z_m: Z}, got a " + StrictMap::kindOf(list));
    for (std::size_t i = 0; i < list.size(); ++i) {
      const YAML::Node e = list[i];
      const StrictMap im(e, path, "images[" + std::to_string(i) + "]", {"file", "z_m"});
      ManifestImage mi;
      mi.place = placeOf(path, e);
      mi.file = resolveRelativeTo(path, im.string("file"));
      if (im.has("z_m")) {
        mi.z_m = im.number("z_m");
        if (!(mi.z_m > 0)) throw ConfigError(im.place("z_m") + ": expected a distance > 0 [m], got " + im.get("z_m").Scalar());
      }
      out.images.push_back(mi);
    }
  }
  return out;
}

CalibrationManifest loadCalibrationManifest(const std::string& path) {
  return parseCalibrationManifest(readFile(path), path);
}

std::string calibrationManifestYaml(const CalibrationManifest& m, const std::string& comment) {
  const CalibrationManifest d;
  YAML::Emitter e;
  e << YAML::BeginMap;
  e << YAML::Key << "model" << YAML::Value << modelFor(m.path, m.model, "model");
  if (!m.targets.empty()) e << YAML::Key << "targets" << YAML::Value << pathFor(m.path, m.targets, "targets");
  if (!m.range_report.empty())
    e << YAML::Key << "range_report" << YAML::Value << pathFor(m.path, m.range_report, "range_report");
  if (!m.hold.empty()) {
    e << YAML::Key << "hold" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (RefineParam p : m.hold) e << toString(p);
    e << YAML::EndSeq;
  }
  if (m.window_px != d.window_px) e << YAML::Key << "window_px" << YAML::Value << m.window_px;
  if (m.pixel_sigma_px != d.pixel_sigma_px) number(e << YAML::Key << "pixel_sigma_px", m.pixel_sigma_px);
  if (m.survey_sigma_m != d.survey_sigma_m) number(e << YAML::Key << "survey_sigma_m", m.survey_sigma_m);
  if (m.range_sigma_m != d.range_sigma_m) number(e << YAML::Key << "range_sigma_m", m.range_sigma_m);
  if (m.plane_distance_sigma_m != d.plane_distance_sigma_m)
    number(e << YAML::Key << "plane_distance_sigma_m", m.plane_distance_sigma_m);
  if (m.samples_per_plane != d.samples_per_plane) e << YAML::Key << "samples_per_plane" << YAML::Value << m.samples_per_plane;
  if (!m.images.empty()) {
    e << YAML::Key << "images" << YAML::Value << YAML::BeginSeq;
    for (const ManifestImage& im : m.images) {
      e << YAML::Flow << YAML::BeginMap << YAML::Key << "file" << YAML::Value << pathFor(m.path, im.file, "images");
      if (std::isfinite(im.z_m)) number(e << YAML::Key << "z_m", im.z_m);
      e << YAML::EndMap;
    }
    e << YAML::EndSeq;
  }
  e << YAML::EndMap;
  if (!e.good()) throw InputError(m.path + ": cannot write the manifest: " + e.GetLastError());
  return commentBlock(comment) + e.c_str() + "\n";
}

// ---------------------------------------------------------------------------------------------

TargetsCsv parseTargetsCsv(const std::string& text, const std::string& where) {
  TargetsCsv out;
  out.path = where;
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  std::map<std::string, int> col_of;  // column name -> field index
  std::vector<std::string> names;
  bool header = false;
  std::map<std::string, int> seen_ids;
  const std::vector<std::string> required = {"id", "x_m", "y_m", "z_m", "row", "col"};
  while (std::getline(in, line)) {
    ++lineno;
    if (blankOrComment(line)) continue;
    const std::vector<CsvField> f = splitCsvLine(line);
    const std::string at = where + ":" + std::to_string(lineno) + ":";
    if (!header) {
      for (std::size_t i = 0; i < f.size(); ++i) {
        const std::string& n = f[i].text;
        const bool known = n == "range_units" || std::find(required.begin(), required.end(), n) != required.end();
        if (!known)
          throw FormatError(at + std::to_string(f[i].column) + ": unknown column '" + n +
                            "' (expected the header id,x_m,y_m,z_m,row,col and optionally range_units)");
        if (col_of.count(n)) throw FormatError(at + std::to_string(f[i].column) + ": column '" + n + "' given twice");
        col_of[n] = static_cast<int>(i);
        names.push_back(n);
      }
      for (const auto& r : required)
        if (!col_of.count(r))
          throw FormatError(at + "1: header lacks the column '" + r + "' (expected id,x_m,y_m,z_m,row,col[,range_units])");
      out.has_ranges = col_of.count("range_units") > 0;
      header = true;
      continue;
    }
    if (f.size() != names.size())
      throw FormatError(at + "1: expected " + std::to_string(names.size()) + " comma-separated fields (" +
                        std::to_string(names.size()) + " columns in the header), got " + std::to_string(f.size()));
    auto num = [&](const std::string& name) {
      const CsvField& c = f[static_cast<std::size_t>(col_of.at(name))];
      double v = 0;
      if (!StrictMap::parseDouble(c.text, v))
        throw FormatError(at + std::to_string(c.column) + ": column '" + name + "': expected a finite number, got '" +
                          c.text + "'");
      return v;
    };
    auto colAt = [&](const std::string& name) { return std::to_string(f[static_cast<std::size_t>(col_of.at(name))].column); };
    FovTarget t;
    t.id = f[static_cast<std::size_t>(col_of.at("id"))].text;
    if (t.id.empty()) throw FormatError(at + colAt("id") + ": column 'id': empty target id");
    if (seen_ids.count(t.id))
      throw FormatError(at + colAt("id") + ": target id '" + t.id + "' repeats line " + std::to_string(seen_ids[t.id]));
    seen_ids[t.id] = lineno;
    t.position_m = Eigen::Vector3d(num("x_m"), num("y_m"), num("z_m"));
    if (!(t.position_m.z() > 0))
      throw FormatError(at + colAt("z_m") + ": target '" + t.id + "' is behind the scanner (z_m = " +
                        f[static_cast<std::size_t>(col_of.at("z_m"))].text + "; expected z_m > 0, in front of it)");
    t.row = num("row");
    t.col = num("col");
    if (t.row < 0) throw FormatError(at + colAt("row") + ": column 'row': expected a pixel row >= 0");
    if (t.col < 0) throw FormatError(at + colAt("col") + ": column 'col': expected a pixel column >= 0");
    if (out.has_ranges) {
      t.range_units = num("range_units");
      if (t.range_units < 0) throw FormatError(at + colAt("range_units") + ": column 'range_units': expected a value >= 0");
    }
    out.targets.push_back(t);
    out.lines.push_back(lineno);
  }
  if (!header) throw FormatError(where + ":1:1: empty targets file (expected the header id,x_m,y_m,z_m,row,col)");
  return out;
}

TargetsCsv loadTargetsCsv(const std::string& path) { return parseTargetsCsv(readFile(path), path); }

void checkTargetsInImage(const TargetsCsv& csv, const ScannerParams& params) {
  for (std::size_t i = 0; i < csv.targets.size(); ++i) {
    const FovTarget& t = csv.targets[i];
    if (t.row > params.rows - 1 || t.col > params.cols - 1)
      throw InputError(csv.path + ":" + std::to_string(csv.lines[i]) + ": target '" + t.id + "' at (row " +
                       std::to_string(t.row) + ", col " + std::to_string(t.col) + ") is outside the " +
                       std::to_string(params.rows) + "x" + std::to_string(params.cols) + " image of the model");
  }
}

std::string targetsCsvText(const std::vector<FovTarget>& targets, bool with_ranges) {
  std::string out = std::string("id,x_m,y_m,z_m,row,col") + (with_ranges ? ",range_units" : "") + "\n";
  for (const FovTarget& t : targets) {
    // An id parseTargetsCsv would read differently: split at a comma or line break, trimmed, or
    // (first on its line) taken for a comment.
    const std::string& id = t.id;
    const char* problem = id.empty()                                   ? "it is empty"
                          : id.find_first_of(",\n\r") != std::string::npos ? "it holds a comma or a line break"
                          : id.front() == '#'                            ? "it starts with '#' (a comment line)"
                          : (id.front() == ' ' || id.front() == '\t' || id.back() == ' ' || id.back() == '\t')
                              ? "it starts or ends with a blank"
                              : nullptr;
    if (problem) throw InputError("targets CSV: cannot write target id '" + id + "': " + problem);
    // Numbers in their shortest exact form: the CSV reads back to the same doubles.
    out += id + "," + formatNumber(t.position_m.x()) + "," + formatNumber(t.position_m.y()) + "," +
           formatNumber(t.position_m.z()) + "," + formatNumber(t.row) + "," + formatNumber(t.col);
    if (with_ranges) out += "," + formatNumber(t.range_units);
    out += "\n";
  }
  return out;
}

// ---------------------------------------------------------------------------------------------

ValidationManifest parseValidationManifest(const std::string& text, const std::string& path) {
  const YAML::Node top = loadTop(text, path);
  const StrictMap m(top, path, "validation manifest", {"start_model", "reports", "thresholds", "plane_extraction", "targets", "images"});
  ValidationManifest out;
  out.path = path;
  if (m.has("start_model")) out.start_model = resolveModel(path, m.string("start_model"));
  if (m.has("targets")) out.targets = resolveRelativeTo(path, m.string("targets"));
  if (m.has("reports")) {
    const StrictMap r(m.get("reports"), path, "reports", {"range", "fov", "refine", "targets"});
    if (r.has("targets")) out.targets_report = resolveRelativeTo(path, r.string("targets"));
    if (r.has("range")) out.range_report = resolveRelativeTo(path, r.string("range"));
    if (r.has("fov")) out.fov_report = resolveRelativeTo(path, r.string("fov"));
    if (r.has("refine")) out.refine_report = resolveRelativeTo(path, r.string("refine"));
  }
  if (m.has("thresholds")) {
    const StrictMap t(m.get("thresholds"), path, "thresholds",
                      {"plane_rms_m", "angle_error_deg", "target_rms_px", "range_rms_units"});
    ReportThresholds& th = out.thresholds;
    th.plane_rms_m = t.positive("plane_rms_m", th.plane_rms_m);
    th.angle_error_deg = t.positive("angle_error_deg", th.angle_error_deg);
    th.target_rms_px = t.positive("target_rms_px", th.target_rms_px);
    th.range_rms_units = t.positive("range_rms_units", th.range_rms_units);
  }
  if (m.has("plane_extraction")) {
    const StrictMap p(m.get("plane_extraction"), path, "plane_extraction", {"distance_threshold_m", "min_points"});
    out.distance_threshold_m = p.positive("distance_threshold_m", out.distance_threshold_m);
    out.min_points = p.integer("min_points", out.min_points, 10);
  }
  const YAML::Node list = m.get("images");
  if (!list.IsSequence() || list.size() == 0)
    throw ConfigError(m.place("images") + ": expected a non-empty list of validation images");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string what = "images[" + std::to_string(i) + "]";
    const StrictMap im(list[i], path, what, {"file", "planes", "angles"});
    ValidationImage vi;
    vi.place = placeOf(path, list[i]);
    vi.file = resolveRelativeTo(path, im.string("file"));
    const YAML::Node planes = im.get("planes");
    std::set<std::string> ids;
    if (planes.IsScalar()) {
      if (planes.Scalar() != "auto")
        throw ConfigError(im.place("planes") + ": expected 'auto' or a list of {id: NAME, pixel: [row, col]}");
      vi.auto_planes = true;
    } else if (planes.IsSequence()) {
      for (std::size_t k = 0; k < planes.size(); ++k) {
        const StrictMap pm(planes[k], path, what + ".planes[" + std::to_string(k) + "]", {"id", "pixel"});
        ValidationPlane vp;
        vp.place = placeOf(path, planes[k]);
        vp.id = pm.string("id");
        if (!ids.insert(vp.id).second) throw ConfigError(pm.place("id") + ": plane id '" + vp.id + "' given twice");
        const YAML::Node px = pm.get("pixel");
        double r = 0, c = 0;
        if (!px.IsSequence() || px.size() != 2 || !px[0].IsScalar() || !px[1].IsScalar() ||
            !StrictMap::parseDouble(px[0].Scalar(), r) || !StrictMap::parseDouble(px[1].Scalar(), c) ||
            r != std::floor(r) || c != std::floor(c) || r < 0 || c < 0 ||
            r >= static_cast<double>(kMaxImagePixels) || c >= static_cast<double>(kMaxImagePixels))
          throw ConfigError(pm.place("pixel") + ": expected [row, col], two integer pixel indices >= 0 (and below "
                            "2^26, the most pixels an image holds: docs/limits.md)");
        vp.row = static_cast<int>(r);
        vp.col = static_cast<int>(c);
        vi.planes.push_back(vp);
      }
    } else {
      throw ConfigError(im.place("planes") + ": expected 'auto' or a list of {id: NAME, pixel: [row, col]}");
    }
    if (im.has("angles")) {
      const YAML::Node angles = im.get("angles");
      if (!angles.IsSequence()) throw ConfigError(im.place("angles") + ": expected a list of {a: ID, b: ID, known_deg: A}");
      for (std::size_t k = 0; k < angles.size(); ++k) {
        const StrictMap am(angles[k], path, what + ".angles[" + std::to_string(k) + "]", {"a", "b", "known_deg"});
        ValidationAngle va;
        va.place = placeOf(path, angles[k]);
        va.a = am.string("a");
        va.b = am.string("b");
        va.known_deg = am.number("known_deg");
        if (va.known_deg < 0 || va.known_deg > 90)
          throw ConfigError(am.place("known_deg") + ": expected an angle in [0, 90] deg (SegComp measure)");
        if (!vi.auto_planes) {
          if (!ids.count(va.a)) throw ConfigError(am.place("a") + ": no plane with id '" + va.a + "' in this image");
          if (!ids.count(va.b)) throw ConfigError(am.place("b") + ": no plane with id '" + va.b + "' in this image");
        }
        if (va.a == va.b) throw ConfigError(am.place("b") + ": an angle needs two different planes");
        vi.angles.push_back(va);
      }
    }
    out.images.push_back(vi);
  }
  return out;
}

ValidationManifest loadValidationManifest(const std::string& path) {
  return parseValidationManifest(readFile(path), path);
}

std::string validationManifestYaml(const ValidationManifest& v, const std::string& comment) {
  const ValidationManifest d;
  YAML::Emitter e;
  e << YAML::BeginMap;
  if (!v.start_model.empty()) e << YAML::Key << "start_model" << YAML::Value << modelFor(v.path, v.start_model, "start_model");
  if (!v.range_report.empty() || !v.fov_report.empty() || !v.refine_report.empty() || !v.targets_report.empty()) {
    e << YAML::Key << "reports" << YAML::Value << YAML::Flow << YAML::BeginMap;
    if (!v.range_report.empty()) e << YAML::Key << "range" << YAML::Value << pathFor(v.path, v.range_report, "reports");
    if (!v.fov_report.empty()) e << YAML::Key << "fov" << YAML::Value << pathFor(v.path, v.fov_report, "reports");
    if (!v.refine_report.empty()) e << YAML::Key << "refine" << YAML::Value << pathFor(v.path, v.refine_report, "reports");
    if (!v.targets_report.empty())
      e << YAML::Key << "targets" << YAML::Value << pathFor(v.path, v.targets_report, "reports");
    e << YAML::EndMap;
  }
  const ReportThresholds& t = v.thresholds;
  const ReportThresholds& dt = d.thresholds;
  if (t.plane_rms_m != dt.plane_rms_m || t.angle_error_deg != dt.angle_error_deg || t.target_rms_px != dt.target_rms_px ||
      t.range_rms_units != dt.range_rms_units) {
    e << YAML::Key << "thresholds" << YAML::Value << YAML::Flow << YAML::BeginMap;
    number(e << YAML::Key << "plane_rms_m", t.plane_rms_m);
    number(e << YAML::Key << "angle_error_deg", t.angle_error_deg);
    number(e << YAML::Key << "target_rms_px", t.target_rms_px);
    number(e << YAML::Key << "range_rms_units", t.range_rms_units);
    e << YAML::EndMap;
  }
  if (v.distance_threshold_m != d.distance_threshold_m || v.min_points != d.min_points) {
    e << YAML::Key << "plane_extraction" << YAML::Value << YAML::Flow << YAML::BeginMap;
    number(e << YAML::Key << "distance_threshold_m", v.distance_threshold_m);
    e << YAML::Key << "min_points" << YAML::Value << v.min_points << YAML::EndMap;
  }
  if (!v.targets.empty()) e << YAML::Key << "targets" << YAML::Value << pathFor(v.path, v.targets, "targets");
  e << YAML::Key << "images" << YAML::Value << YAML::BeginSeq;
  for (const ValidationImage& im : v.images) {
    e << YAML::BeginMap << YAML::Key << "file" << YAML::Value << pathFor(v.path, im.file, "images");
    e << YAML::Key << "planes" << YAML::Value;
    if (im.auto_planes) {
      e << "auto";
    } else {
      e << YAML::BeginSeq;
      for (const ValidationPlane& p : im.planes)
        e << YAML::Flow << YAML::BeginMap << YAML::Key << "id" << YAML::Value << p.id << YAML::Key << "pixel"
          << YAML::Value << YAML::Flow << YAML::BeginSeq << p.row << p.col << YAML::EndSeq << YAML::EndMap;
      e << YAML::EndSeq;
    }
    if (!im.angles.empty()) {
      e << YAML::Key << "angles" << YAML::Value << YAML::BeginSeq;
      for (const ValidationAngle& a : im.angles) {
        e << YAML::Flow << YAML::BeginMap << YAML::Key << "a" << YAML::Value << a.a << YAML::Key << "b" << YAML::Value
          << a.b;
        number(e << YAML::Key << "known_deg", a.known_deg);
        e << YAML::EndMap;
      }
      e << YAML::EndSeq;
    }
    e << YAML::EndMap;
  }
  e << YAML::EndSeq << YAML::EndMap;
  if (!e.good()) throw InputError(v.path + ": cannot write the manifest: " + e.GetLastError());
  return commentBlock(comment) + e.c_str() + "\n";
}

}  // namespace rangenav
