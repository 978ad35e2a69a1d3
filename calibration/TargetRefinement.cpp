// Sub-pixel target centres: background-subtracted centroid and a 2-D Gaussian fit (Eigen LM).
#include "calibration/TargetRefinement.hpp"

#include "calibration/Csv.hpp"

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>

#include "calibration/LevenbergMarquardt.hpp"
#include "calibration/Median.hpp"
#include "core/Error.hpp"

namespace rangenav {

namespace {

std::string num(double v, int precision = 4) {
  std::ostringstream os;
  os.precision(precision);
  os << v;
  return os.str();
}

std::string at(double row, double col) { return "(row " + num(row, 6) + ", col " + num(col, 6) + ")"; }

using calibration_detail::medianOf;

/// One window position: its statistics and the bright blob in it.
struct Window {
  int r0 = 0, c0 = 0;      // top-left pixel
  int w = 0;               // side [px]
  double background = 0, noise = 0, border_rms = 0;
  double peak = 0;         // max - background
  std::vector<int> blob;   // window-local indices (r * w + c) of the blob above half the peak
  bool touches_border = false;
};

/// Background, noise, the blob and the checks that do not depend on the method.
Window analyse(const IntensityImage& im, int ir, int ic, const TargetRefineOptions& o, const std::string& where) {
  Window win;
  win.w = o.window_px;
  const int h = o.window_px / 2;
  win.r0 = ir - h;
  win.c0 = ic - h;
  const int w = win.w;
  auto I = [&](int r, int c) { return im.at(win.r0 + r, win.c0 + c); };

  // Background and noise from the border.
  std::vector<double> border;
  for (int k = 0; k < w; ++k) {
    border.push_back(I(0, k));
    border.push_back(I(w - 1, k));
  }
  for (int k = 1; k < w - 1; ++k) {
    border.push_back(I(k, 0));
    border.push_back(I(k, w - 1));
  }
  win.background = medianOf(border);
  std::vector<double> dev;
  double ss = 0;
  for (double b : border) {
    dev.push_back(std::fabs(b - win.background));
    ss += (b - win.background) * (b - win.background);
  }
  win.border_rms = std::sqrt(ss / static_cast<double>(border.size()));
  win.noise = std::max(1.4826 * medianOf(dev), o.noise_floor);

  // A peak above the background?
  double mx = -std::numeric_limits<double>::infinity();
  for (int r = 0; r < w; ++r)
    for (int c = 0; c < w; ++c) mx = std::max(mx, I(r, c));
  win.peak = mx - win.background;
  const double need = std::max(o.min_snr * win.noise, o.min_contrast);
  if (!(win.peak >= need))
    throw DegenerateError(where + ": no peak above the background in the " + std::to_string(w) + " px window at " +
                          at(ir, ic) + " (brightest pixel " + num(win.peak) + " above the background " +
                          num(win.background) + ", expected at least " + num(need) + " = max(" + num(o.min_snr) +
                          " x noise " + num(win.noise) + ", " + num(o.min_contrast) + "))");

  // Bright blobs: 4-connected pixels above half the peak.
  const double half = win.background + 0.5 * win.peak;
  std::vector<int> label(static_cast<std::size_t>(w * w), 0);
  std::vector<std::vector<int>> blobs;
  for (int s = 0; s < w * w; ++s) {
    if (label[static_cast<std::size_t>(s)] || !(I(s / w, s % w) > half)) continue;
    std::vector<int> comp{s}, stack{s};
    label[static_cast<std::size_t>(s)] = static_cast<int>(blobs.size()) + 1;
    while (!stack.empty()) {
      const int p = stack.back();
      stack.pop_back();
      const int pr = p / w, pc = p % w;
      const int nb[4][2] = {{pr - 1, pc}, {pr + 1, pc}, {pr, pc - 1}, {pr, pc + 1}};
      for (const auto& q : nb) {
        if (q[0] < 0 || q[0] >= w || q[1] < 0 || q[1] >= w) continue;
        const int qi = q[0] * w + q[1];
        if (label[static_cast<std::size_t>(qi)] || !(I(q[0], q[1]) > half)) continue;
        label[static_cast<std::size_t>(qi)] = label[static_cast<std::size_t>(s)];
        comp.push_back(qi);
        stack.push_back(qi);
      }
    }
    blobs.push_back(std::move(comp));
  }
  std::sort(blobs.begin(), blobs.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  if (blobs.size() > 1 && blobs[1].size() >= 2)
    throw DegenerateError(where + ": two peaks in the " + std::to_string(w) + " px window at " + at(ir, ic) + " (blobs of " +
                          std::to_string(blobs[0].size()) + " and " + std::to_string(blobs[1].size()) +
                          " px above half the peak); expected one target per window (use a smaller --window-px)");
  win.blob = blobs.front();
  int saturated = 0;
  for (int p : win.blob) {
    const int r = p / w, c = p % w;
    if (I(r, c) >= o.saturation_level) ++saturated;
    if (r == 0 || c == 0 || r == w - 1 || c == w - 1) win.touches_border = true;
  }
  if (saturated > o.max_saturated_fraction * static_cast<double>(win.blob.size()))
    throw DegenerateError(where + ": saturated target at " + at(ir, ic) + ": " + std::to_string(saturated) + " of its " +
                          std::to_string(win.blob.size()) + " pixels at or above " + num(o.saturation_level) +
                          " (expected at most " + num(100.0 * o.max_saturated_fraction) +
                          " %); its centre cannot be located");
  return win;
}

struct Centroid {
  double row = 0, col = 0, var_row = 0, var_col = 0, m2_row = 0, m2_col = 0;
};

/// Intensity-weighted centroid of w = max(I - background - 3 noise, 0) over the window.
Centroid centroidOf(const IntensityImage& im, const Window& win, const std::string& where) {
  const double t = win.background + 3.0 * win.noise;
  double W = 0, sr = 0, sc = 0;
  for (int r = 0; r < win.w; ++r)
    for (int c = 0; c < win.w; ++c) {
      const double v = im.at(win.r0 + r, win.c0 + c) - t;
      if (v <= 0) continue;
      W += v;
      sr += v * (win.r0 + r);
      sc += v * (win.c0 + c);
    }
  if (!(W > 0)) throw DegenerateError(where + ": no pixel above the background in the window");
  Centroid out;
  out.row = sr / W;
  out.col = sc / W;
  double qr = 0, qc = 0, mr = 0, mc = 0;
  for (int r = 0; r < win.w; ++r)
    for (int c = 0; c < win.w; ++c) {
      const double v = im.at(win.r0 + r, win.c0 + c) - t;
      if (v <= 0) continue;
      const double dr = win.r0 + r - out.row, dc = win.c0 + c - out.col;
      qr += dr * dr;
      qc += dc * dc;
      mr += v * dr * dr;
      mc += v * dc * dc;
    }
  // d(centroid)/dI_i = (x_i - centroid) / W for every pixel with positive weight.
  out.var_row = win.noise * win.noise * qr / (W * W);
  out.var_col = win.noise * win.noise * qc / (W * W);
  out.m2_row = mr / W;
  out.m2_col = mc / W;
  return out;
}

/// Residuals B + A exp(-(dr^2 / 2 sr^2 + dc^2 / 2 sc^2)) - I over the window; x = (B, A, row,
/// col, log sr, log sc).
struct GaussFunctor : calibration_detail::DynamicLmFunctor {
  const IntensityImage* im = nullptr;
  int r0 = 0, c0 = 0, w = 0;
  int inputs() const { return 6; }
  int values() const { return w * w; }
  void evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::MatrixXd* J) const {
    const double B = x(0), A = x(1), rr = x(2), cc = x(3);
    const double sr = std::exp(x(4)), sc = std::exp(x(5));
    if (f) f->resize(w * w);
    if (J) J->resize(w * w, 6);
    for (int r = 0; r < w; ++r)
      for (int c = 0; c < w; ++c) {
        const int i = r * w + c;
        const double dr = r0 + r - rr, dc = c0 + c - cc;
        const double e = std::exp(-0.5 * (dr * dr / (sr * sr) + dc * dc / (sc * sc)));
        if (f) (*f)(i) = B + A * e - im->at(r0 + r, c0 + c);
        if (J) {
          (*J)(i, 0) = 1.0;
          (*J)(i, 1) = e;
          (*J)(i, 2) = A * e * dr / (sr * sr);
          (*J)(i, 3) = A * e * dc / (sc * sc);
          (*J)(i, 4) = A * e * dr * dr / (sr * sr);
          (*J)(i, 5) = A * e * dc * dc / (sc * sc);
        }
      }
  }
  int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& f) const {
    evaluate(x, &f, nullptr);
    return 0;
  }
  int df(const Eigen::VectorXd& x, Eigen::MatrixXd& J) const {
    evaluate(x, nullptr, &J);
    return 0;
  }
};

bool windowFits(const IntensityImage& im, int ir, int ic, int h) {
  return ir - h >= 0 && ic - h >= 0 && ir + h <= im.rows - 1 && ic + h <= im.cols - 1;
}

// ---------------------------------------------------------------------------------------------
// CSV.


/// Rows of a CSV with exactly the header columns `names` (any order). Calls row(fields by
/// column name, place prefix "file:line:", line) per data line.
struct CsvRow {
  std::map<std::string, CsvField> field;
  std::string at;  // "file:line:"
  int line = 0;
  double number(const std::string& name) const {
    const CsvField& f = field.at(name);
    const char* s = f.text.c_str();
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(s, &end);
    if (f.text.empty() || end != s + f.text.size() || errno == ERANGE || !std::isfinite(v))
      throw FormatError(at + std::to_string(f.column) + ": column '" + name + "': expected a finite number, got '" +
                        f.text + "'");
    return v;
  }
  std::string place(const std::string& name) const { return at + std::to_string(field.at(name).column); }
};

std::vector<CsvRow> readCsv(const std::string& text, const std::string& where, const std::vector<std::string>& names) {
  std::string header_text;
  for (std::size_t i = 0; i < names.size(); ++i) header_text += (i ? "," : "") + names[i];
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  std::vector<std::string> order;
  std::vector<CsvRow> rows;
  std::map<std::string, int> seen_ids;
  while (std::getline(in, line)) {
    ++lineno;
    if (blankOrComment(line)) continue;
    const std::vector<CsvField> f = splitCsvLine(line);
    const std::string prefix = where + ":" + std::to_string(lineno) + ":";
    if (order.empty()) {
      for (const CsvField& h : f) {
        if (std::find(names.begin(), names.end(), h.text) == names.end())
          throw FormatError(prefix + std::to_string(h.column) + ": unknown column '" + h.text + "' (expected the header " +
                            header_text + ")");
        if (std::find(order.begin(), order.end(), h.text) != order.end())
          throw FormatError(prefix + std::to_string(h.column) + ": column '" + h.text + "' given twice");
        order.push_back(h.text);
      }
      for (const std::string& n : names)
        if (std::find(order.begin(), order.end(), n) == order.end())
          throw FormatError(prefix + "1: header lacks the column '" + n + "' (expected " + header_text + ")");
      continue;
    }
    if (f.size() != order.size())
      throw FormatError(prefix + "1: expected " + std::to_string(order.size()) + " comma-separated fields (" + header_text +
                        "), got " + std::to_string(f.size()));
    CsvRow row;
    row.at = prefix;
    row.line = lineno;
    for (std::size_t i = 0; i < f.size(); ++i) row.field[order[i]] = f[i];
    const CsvField& id = row.field.at("id");
    if (id.text.empty()) throw FormatError(prefix + std::to_string(id.column) + ": column 'id': empty target id");
    if (seen_ids.count(id.text))
      throw FormatError(prefix + std::to_string(id.column) + ": target id '" + id.text + "' repeats line " +
                        std::to_string(seen_ids[id.text]));
    seen_ids[id.text] = lineno;
    rows.push_back(std::move(row));
  }
  if (order.empty()) throw FormatError(where + ":1:1: empty file (expected the header " + header_text + ")");
  if (rows.empty()) throw FormatError(where + ":" + std::to_string(lineno) + ":1: no targets after the header");
  return rows;
}

}  // namespace

std::string toString(TargetMethod m) { return m == TargetMethod::Centroid ? "centroid" : "gaussian"; }

TargetMethod targetMethodFromString(const std::string& s, const std::string& where) {
  if (s == "centroid") return TargetMethod::Centroid;
  if (s == "gaussian") return TargetMethod::Gaussian;
  throw InputError(where + ": unknown target method '" + s + "' (expected centroid or gaussian)");
}

void validate(const TargetRefineOptions& o) {
  if (o.window_px < 5 || o.window_px % 2 == 0)
    throw ConfigError("target refinement: window_px: expected an odd window of at least 5 px, got " +
                      std::to_string(o.window_px));
  if (o.max_recentre < 1) throw ConfigError("target refinement: max_recentre: expected >= 1");
  if (!(o.saturation_level > 0)) throw ConfigError("target refinement: saturation_level: expected > 0 (inf: none)");
  if (!(o.max_saturated_fraction >= 0 && o.max_saturated_fraction <= 1))
    throw ConfigError("target refinement: max_saturated_fraction: expected a value in [0, 1]");
  if (!(o.min_snr >= 0) || !(o.min_contrast >= 0) || !(o.noise_floor >= 0) || !std::isfinite(o.noise_floor))
    throw ConfigError("target refinement: min_snr, min_contrast and noise_floor: expected finite values >= 0");
  if (o.max_function_evaluations < 10) throw ConfigError("target refinement: max_function_evaluations: expected >= 10");
}

RefinedTarget refineTarget(const IntensityImage& im, double row, double col, const TargetRefineOptions& o,
                           const std::string& where) {
  validate(o);
  if (im.rows <= 0 || im.cols <= 0 ||
      im.value.size() != static_cast<std::size_t>(im.rows) * static_cast<std::size_t>(im.cols))
    throw InputError(where + ": intensity image of " + std::to_string(im.rows) + "x" + std::to_string(im.cols) +
                     " pixels holds " + std::to_string(im.value.size()) + " values");
  if (!std::isfinite(row) || !std::isfinite(col) || row < -0.5 || col < -0.5 || row > im.rows - 0.5 ||
      col > im.cols - 0.5)
    throw InputError(where + ": approximate position " + at(row, col) + " is outside the " + std::to_string(im.rows) +
                     "x" + std::to_string(im.cols) + " image");
  const int h = o.window_px / 2;
  RefinedTarget out;

  // 1. Centroid, moving the window until its integer centre repeats.
  double r = row, c = col;
  Window win;
  Centroid cen;
  int it = 0;
  for (;; ++it) {
    const int ir = static_cast<int>(std::lround(r)), ic = static_cast<int>(std::lround(c));
    if (!windowFits(im, ir, ic, h)) {
      if (it == 0)
        throw DegenerateError(where + ": target too close to the image border: the " + std::to_string(o.window_px) +
                              " px window around " + at(row, col) + " needs " + std::to_string(h) +
                              " px on every side in the " + std::to_string(im.rows) + "x" + std::to_string(im.cols) +
                              " image (a smaller --window-px may fit)");
      throw DegenerateError(where + ": the window walked outside the image: the centroid moved from " + at(row, col) +
                            " to " + at(r, c) + " after " + std::to_string(it) + " re-centrings");
    }
    win = analyse(im, ir, ic, o, where);
    cen = centroidOf(im, win, where);
    r = cen.row;
    c = cen.col;
    if (std::lround(r) == ir && std::lround(c) == ic) break;
    if (it + 1 >= o.max_recentre)
      throw DegenerateError(where + ": the centroid did not settle after " + std::to_string(o.max_recentre) +
                            " re-centrings (last " + at(r, c) + ")");
  }
  out.iterations = it + 1;
  if (std::hypot(r - row, c - col) > h)
    throw DegenerateError(where + ": the target found at " + at(r, c) + " is " + num(std::hypot(r - row, c - col)) +
                          " px from the approximate position " + at(row, col) +
                          ", more than half the window: not the target expected there");
  if (win.touches_border)
    throw DegenerateError(where + ": the target at " + at(r, c) + " (" + std::to_string(win.blob.size()) +
                          " px above half its peak) does not fit the " + std::to_string(o.window_px) +
                          " px window (use a larger --window-px)");
  out.row = r;
  out.col = c;
  out.row_sigma_px = std::sqrt(cen.var_row);
  out.col_sigma_px = std::sqrt(cen.var_col);
  out.peak = win.peak;
  out.background = win.background;
  out.noise = win.noise;
  out.width_row_px = std::sqrt(cen.m2_row);
  out.width_col_px = std::sqrt(cen.m2_col);
  out.residual_rms = win.border_rms;
  out.blob_pixels = static_cast<int>(win.blob.size());

  // 2. Gaussian fit, started from the centroid, re-windowed on the fitted centre.
  if (o.method == TargetMethod::Gaussian) {
    Eigen::VectorXd x(6);
    x << win.background, win.peak, r, c, std::log(std::clamp(out.width_row_px, 0.5, 1.0 * h)),
        std::log(std::clamp(out.width_col_px, 0.5, 1.0 * h));
    GaussFunctor fn;
    fn.im = &im;
    fn.w = o.window_px;
    for (int pass = 0;; ++pass) {
      const int ir = static_cast<int>(std::lround(x(2))), ic = static_cast<int>(std::lround(x(3)));
      if (!windowFits(im, ir, ic, h))
        throw DegenerateError(where + ": the Gaussian fit walked the window outside the image (centre " +
                              at(x(2), x(3)) + ")");
      fn.r0 = ir - h;
      fn.c0 = ic - h;
      Eigen::LevenbergMarquardt<GaussFunctor> lm(fn);
      lm.parameters.maxfev = o.max_function_evaluations;
      lm.parameters.xtol = 1e-12;
      lm.parameters.ftol = 1e-12;
      lm.minimize(x);
      ++out.iterations;
      const bool sane = x.allFinite() && x(1) > 0 && std::exp(x(4)) < o.window_px && std::exp(x(5)) < o.window_px &&
                        std::exp(x(4)) > 0.05 && std::exp(x(5)) > 0.05 && std::fabs(x(2) - ir) <= h - 1 &&
                        std::fabs(x(3) - ic) <= h - 1;
      if (!sane)
        throw DegenerateError(where + ": the Gaussian fit diverged (centre " + at(x(2), x(3)) + ", amplitude " +
                              num(x(1)) + ", sigmas " + num(std::exp(x(4))) + ", " + num(std::exp(x(5))) +
                              " px); the target is not blob-like in this window");
      if ((std::lround(x(2)) == ir && std::lround(x(3)) == ic) || pass == 2) break;
    }
    Eigen::VectorXd f;
    Eigen::MatrixXd J;
    fn.evaluate(x, &f, &J);
    const double n = static_cast<double>(f.size());
    const double s2 = f.squaredNorm() / (n - 6.0);
    const Eigen::MatrixXd cov = s2 * (J.transpose() * J).ldlt().solve(Eigen::MatrixXd::Identity(6, 6));
    out.row = x(2);
    out.col = x(3);
    out.row_sigma_px = std::sqrt(std::max(cov(2, 2), 0.0));
    out.col_sigma_px = std::sqrt(std::max(cov(3, 3), 0.0));
    out.background = x(0);
    out.peak = x(1);
    out.width_row_px = std::exp(x(4));
    out.width_col_px = std::exp(x(5));
    out.residual_rms = std::sqrt(f.squaredNorm() / n);
    if (std::hypot(out.row - row, out.col - col) > h)
      throw DegenerateError(where + ": the Gaussian fit found the target at " + at(out.row, out.col) + ", " +
                            num(std::hypot(out.row - row, out.col - col)) + " px from the approximate position " +
                            at(row, col) + ", more than half the window");
  }
  out.sigma_px = std::sqrt(0.5 * (out.row_sigma_px * out.row_sigma_px + out.col_sigma_px * out.col_sigma_px));
  out.shift_px = std::hypot(out.row - row, out.col - col);
  return out;
}

std::vector<ApproxTarget> parseApproxCsv(const std::string& text, const std::string& where) {
  std::vector<ApproxTarget> out;
  for (const CsvRow& row : readCsv(text, where, {"id", "row", "col"})) {
    ApproxTarget t;
    t.id = row.field.at("id").text;
    t.row = row.number("row");
    t.col = row.number("col");
    t.line = row.line;
    if (t.row < 0) throw FormatError(row.place("row") + ": column 'row': expected a pixel row >= 0");
    if (t.col < 0) throw FormatError(row.place("col") + ": column 'col': expected a pixel column >= 0");
    out.push_back(t);
  }
  return out;
}

std::vector<SurveyPoint> parseSurveyCsv(const std::string& text, const std::string& where) {
  std::vector<SurveyPoint> out;
  for (const CsvRow& row : readCsv(text, where, {"id", "x_m", "y_m", "z_m"})) {
    SurveyPoint p;
    p.id = row.field.at("id").text;
    p.position_m = Eigen::Vector3d(row.number("x_m"), row.number("y_m"), row.number("z_m"));
    p.line = row.line;
    if (!(p.position_m.z() > 0))
      throw FormatError(row.place("z_m") + ": target '" + p.id + "' is behind the scanner (z_m = " +
                        row.field.at("z_m").text + "; expected z_m > 0, in front of it)");
    out.push_back(p);
  }
  return out;
}

bool targetWindowFits(double row, double col, int rows, int cols, const TargetRefineOptions& options) {
  const int h = options.window_px / 2;
  const long ir = std::lround(row), ic = std::lround(col);
  return ir - h >= 0 && ic - h >= 0 && ir + h <= rows - 1 && ic + h <= cols - 1;
}

TargetRefinementResult refineTargets(const IntensityImage& image, const std::vector<ApproxTarget>& approx,
                                     const TargetRefineOptions& options, const std::string& approx_file,
                                     std::size_t min_targets) {
  if (approx.empty()) throw InputError(approx_file + ": no targets to refine");
  TargetRefinementResult out;
  for (const ApproxTarget& a : approx) {
    const std::string where = approx_file + ":" + std::to_string(a.line) + ": target '" + a.id + "'";
    try {
      RefinedTarget t = refineTarget(image, a.row, a.col, options, where);
      t.id = a.id;
      out.refined.push_back(t);
    } catch (const DegenerateError& e) {
      out.skipped.push_back({a.id, a.line, a.row, a.col, e.what()});
    }
  }
  if (out.refined.size() < min_targets) {
    std::string reasons;
    for (std::size_t i = 0; i < out.skipped.size() && i < 3; ++i) reasons += (i ? "; " : "") + out.skipped[i].reason;
    if (out.skipped.size() > 3) reasons += "; ...";
    throw DegenerateError(approx_file + ": " + std::to_string(out.refined.size()) + " of " + std::to_string(approx.size()) +
                          " targets located, " + std::to_string(min_targets) + " needed; left out: " + reasons);
  }
  return out;
}

std::vector<FovTarget> joinWithSurvey(const std::vector<RefinedTarget>& refined, const std::vector<ApproxTarget>& approx,
                                      const std::string& approx_file, const std::vector<SurveyPoint>& survey,
                                      const std::string& survey_file) {
  std::map<std::string, const SurveyPoint*> by_id;
  for (const SurveyPoint& s : survey) by_id[s.id] = &s;
  std::map<std::string, int> approx_line;
  for (const ApproxTarget& a : approx) approx_line[a.id] = a.line;
  std::vector<FovTarget> out;
  for (const RefinedTarget& t : refined) {
    const auto it = by_id.find(t.id);
    if (it == by_id.end())
      throw InputError(approx_file + ":" + std::to_string(approx_line.count(t.id) ? approx_line[t.id] : 0) + ": target '" +
                       t.id + "' is not in the survey " + survey_file);
    FovTarget f;
    f.id = t.id;
    f.position_m = it->second->position_m;
    f.row = t.row;
    f.col = t.col;
    out.push_back(f);
  }
  for (const SurveyPoint& s : survey)
    if (!approx_line.count(s.id))
      throw InputError(survey_file + ":" + std::to_string(s.line) + ": target '" + s.id +
                       "' has no approximate position in " + approx_file);
  return out;
}

std::string refinedTargetsCsvText(const std::vector<RefinedTarget>& refined) {
  std::ostringstream os;
  os.precision(12);
  os << "id,row,col,sigma_px,peak,background\n";
  for (const RefinedTarget& t : refined)
    os << t.id << "," << t.row << "," << t.col << "," << t.sigma_px << "," << t.peak << "," << t.background << "\n";
  return os.str();
}

std::string skippedTargetsCsvComment(const std::vector<SkippedTarget>& skipped) {
  std::string out;
  for (const SkippedTarget& t : skipped) {
    std::string reason = t.reason;
    std::replace(reason.begin(), reason.end(), '\n', ' ');
    out += "# left out: " + t.id + " " + at(t.row, t.col) + ": " + reason + "\n";
  }
  return out;
}

std::string targetRefinementJson(const TargetRefinementResult& r, const TargetRefineOptions& options) {
  using nlohmann::json;
  json refined = json::array(), skipped = json::array();
  for (const RefinedTarget& t : r.refined)
    refined.push_back({{"id", t.id},
                       {"row", t.row},
                       {"col", t.col},
                       {"row_sigma_px", t.row_sigma_px},
                       {"col_sigma_px", t.col_sigma_px},
                       {"sigma_px", t.sigma_px},
                       {"peak", t.peak},
                       {"background", t.background},
                       {"shift_px", t.shift_px}});
  for (const SkippedTarget& t : r.skipped)
    skipped.push_back({{"id", t.id}, {"line", t.line}, {"row", t.row}, {"col", t.col}, {"reason", t.reason}});
  const json j = {{"step", "targets"},
                  {"method", toString(options.method)},
                  {"window_px", options.window_px},
                  {"refined", refined},
                  {"skipped", skipped}};
  return j.dump(2) + "\n";
}

}  // namespace rangenav
