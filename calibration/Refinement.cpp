#include "calibration/Refinement.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "calibration/LevenbergMarquardt.hpp"
#include "core/Error.hpp"

namespace rangenav {

std::vector<RefineParam> allRefineParams() {
  return {RefineParam::HFov,      RefineParam::VFov, RefineParam::HOffset, RefineParam::VOffset, RefineParam::Standoff,
          RefineParam::RangeUnit, RefineParam::H2,   RefineParam::H1,      RefineParam::NodAngle, RefineParam::L};
}

std::string toString(RefineParam p) {
  switch (p) {
    case RefineParam::HFov: return "H";
    case RefineParam::VFov: return "V";
    case RefineParam::HOffset: return "H0";
    case RefineParam::VOffset: return "V0";
    case RefineParam::Standoff: return "r0";
    case RefineParam::RangeUnit: return "delta";
    case RefineParam::H2: return "h2";
    case RefineParam::H1: return "h1";
    case RefineParam::NodAngle: return "theta";
    case RefineParam::L: return "l";
  }
  return "?";
}

std::string unitOf(RefineParam p) {
  switch (p) {
    case RefineParam::HFov:
    case RefineParam::VFov:
    case RefineParam::HOffset:
    case RefineParam::VOffset:
    case RefineParam::NodAngle: return "rad";
    case RefineParam::Standoff: return "range units";
    default: return "m";
  }
}

double getParam(const ScannerParams& s, RefineParam p) {
  switch (p) {
    case RefineParam::HFov: return s.h_fov_rad;
    case RefineParam::VFov: return s.v_fov_rad;
    case RefineParam::HOffset: return s.h_offset_rad;
    case RefineParam::VOffset: return s.v_offset_rad;
    case RefineParam::Standoff: return s.standoff_units;
    case RefineParam::RangeUnit: return s.range_unit_m;
    case RefineParam::H2: return s.h2_m;
    case RefineParam::H1: return s.h1_m;
    case RefineParam::NodAngle: return s.nod_angle_rad;
    case RefineParam::L: return s.l_m;
  }
  return 0.0;
}

void setParam(ScannerParams& s, RefineParam p, double v) {
  switch (p) {
    case RefineParam::HFov: s.h_fov_rad = v; break;
    case RefineParam::VFov: s.v_fov_rad = v; break;
    case RefineParam::HOffset: s.h_offset_rad = v; break;
    case RefineParam::VOffset: s.v_offset_rad = v; break;
    case RefineParam::Standoff: s.standoff_units = v; break;
    case RefineParam::RangeUnit: s.range_unit_m = v; break;
    case RefineParam::H2: s.h2_m = v; break;
    case RefineParam::H1: s.h1_m = v; break;
    case RefineParam::NodAngle: s.nod_angle_rad = v; break;
    case RefineParam::L: s.l_m = v; break;
  }
}

namespace {

/// Typical magnitude of each parameter, for finite-difference steps.
double typicalScale(RefineParam p) {
  switch (p) {
    case RefineParam::Standoff: return 100.0;
    case RefineParam::RangeUnit: return 1e-3;
    case RefineParam::H1:
    case RefineParam::H2:
    case RefineParam::L: return 0.01;
    default: return 0.1;
  }
}

std::string num(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}

struct PlanePixel {
  double row, col, range_units;
};

/// One measured plane position: the images taken there share one measured distance, so they
/// share its error too; they give one observation, the mean of their planes' c0.
struct PlanePosition {
  double distance_m = 0.0;          // measured z distance [m]
  std::vector<std::size_t> planes;  // indices of the plane images taken there
};

/// Variance of the rounding of a whole-unit range: 1/12 unit^2.
constexpr double kRoundingVarianceUnits2 = 1.0 / 12.0;

/// True when every value is a whole number (raw ranges as the camera delivers them).
bool allIntegers(const std::vector<double>& v) {
  for (const double x : v)
    if (x != std::floor(x)) return false;
  return !v.empty();
}

/// The least-squares problem: x = [free globals..., (c0, c1, c2) per plane].
struct Problem {
  ScannerParams base;
  std::vector<RefineParam> free;
  const std::vector<FovTarget>* targets = nullptr;
  std::vector<std::vector<PlanePixel>> pixels;  // per plane
  std::vector<double> plane_sigma_m;            // per plane: sigma of a pixel's range residual [m]
  std::vector<PlanePosition> positions;         // measured plane positions (images sharing a z_m)
  RefineOptions opt;
  std::vector<Eigen::Vector3d> target_sigma;    // per target: col [px], row [px], range [m]
  // Range noise lives in raw range units. A residual in metres carries that noise times delta, so
  // least squares would shrink delta to shrink the noise (a bias of about -m sigma_delta^2 / delta).
  // Range residuals are therefore scaled by delta_ref / delta: metres at the starting delta.
  double delta_ref = 1.0;  // [m per range unit]
  std::size_t n_target_res = 0, m = 0;

  std::size_t nGlobal() const { return free.size(); }
  std::size_t nUnknowns() const { return free.size() + 3 * pixels.size(); }

  void layout() {
    n_target_res = 0;
    for (const FovTarget& t : *targets) n_target_res += std::isfinite(t.range_units) ? 3 : 2;
    m = n_target_res;
    for (const std::vector<PlanePixel>& px : pixels) m += px.size();
    m += positions.size();
  }

  ScannerParams paramsOf(const Eigen::VectorXd& x) const {
    ScannerParams p = base;
    for (std::size_t j = 0; j < free.size(); ++j) setParam(p, free[j], x(static_cast<Eigen::Index>(j)));
    return p;
  }

  /// Target residuals into f[0, n_target_res); returns false if the model is invalid at x.
  void targetResiduals(const ScannerModel& model, Eigen::VectorXd& f) const {
    Eigen::Index i = 0;
    for (std::size_t k = 0; k < targets->size(); ++k) {
      const FovTarget& t = (*targets)[k];
      const Eigen::Vector3d& sig = target_sigma[k];
      const PixelCoordinate pc = model.fromPoint(t.position_m);
      f(i++) = (pc.col - t.col) / sig(0);
      f(i++) = (pc.row - t.row) / sig(1);
      if (std::isfinite(t.range_units)) f(i++) = (pc.range_units - t.range_units) * delta_ref / sig(2);
    }
  }

  static void planeOf(const Eigen::VectorXd& x, Eigen::Index o, double& c0, double& c1, double& c2, double& N) {
    c0 = x(o);
    c1 = x(o + 1);
    c2 = x(o + 2);
    N = std::sqrt(1.0 + c1 * c1 + c2 * c2);
  }

  /// Plane k's point residuals starting at f(row0); points in pts.
  void planeResiduals(const ScannerModel& model, const Eigen::VectorXd& x, std::size_t k, Eigen::VectorXd& f,
                      Eigen::Index row0, std::vector<Eigen::Vector3d>* pts) const {
    double c0, c1, c2, N;
    planeOf(x, static_cast<Eigen::Index>(nGlobal() + 3 * k), c0, c1, c2, N);
    const double w = delta_ref / model.params().range_unit_m / plane_sigma_m[k];
    Eigen::Index i = row0;
    for (const PlanePixel& px : pixels[k]) {
      const Eigen::Vector3d p = model.toPoint(px.row, px.col, px.range_units);
      if (pts) pts->push_back(p);
      f(i++) = (p.z() - c0 - c1 * p.x() - c2 * p.y()) / N * w;
    }
  }

  /// Distance residual of each measured position: (mean c0 of its images - distance_m) / sigma.
  void distanceResiduals(const Eigen::VectorXd& x, Eigen::VectorXd& f, Eigen::Index row0) const {
    Eigen::Index i = row0;
    for (const PlanePosition& pos : positions) {
      double mean_c0 = 0.0;
      for (std::size_t k : pos.planes) mean_c0 += x(static_cast<Eigen::Index>(nGlobal() + 3 * k));
      mean_c0 /= static_cast<double>(pos.planes.size());
      f(i++) = (mean_c0 - pos.distance_m) / opt.plane_distance_sigma_m;
    }
  }

  void evaluate(const Eigen::VectorXd& x, Eigen::VectorXd& f, std::vector<std::vector<Eigen::Vector3d>>* pts) const {
    f.resize(static_cast<Eigen::Index>(m));
    const ScannerModel model(paramsOf(x));  // throws ConfigError for parameters out of range
    targetResiduals(model, f);
    Eigen::Index row = static_cast<Eigen::Index>(n_target_res);
    if (pts) pts->assign(pixels.size(), {});
    for (std::size_t k = 0; k < pixels.size(); ++k) {
      planeResiduals(model, x, k, f, row, pts ? &(*pts)[k] : nullptr);
      row += static_cast<Eigen::Index>(pixels[k].size());
    }
    distanceResiduals(x, f, row);
  }

  /// Weighted Jacobian: central differences for the globals, analytic for the plane poses.
  void jacobian(const Eigen::VectorXd& x, Eigen::MatrixXd& J) const {
    J.setZero(static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(nUnknowns()));
    Eigen::VectorXd fp, fm;
    for (std::size_t j = 0; j < free.size(); ++j) {
      const Eigen::Index jj = static_cast<Eigen::Index>(j);
      const double h = 1e-6 * std::max(std::fabs(x(jj)), typicalScale(free[j]));
      Eigen::VectorXd xp = x, xm = x;
      xp(jj) += h;
      xm(jj) -= h;
      evaluate(xp, fp, nullptr);
      evaluate(xm, fm, nullptr);
      J.col(jj) = (fp - fm) / (2 * h);
    }
    Eigen::VectorXd f;
    std::vector<std::vector<Eigen::Vector3d>> pts;
    evaluate(x, f, &pts);
    Eigen::Index row = static_cast<Eigen::Index>(n_target_res);
    const double delta_scale = delta_ref / paramsOf(x).range_unit_m;
    for (std::size_t k = 0; k < pixels.size(); ++k) {
      const double w = delta_scale / plane_sigma_m[k];
      const Eigen::Index o = static_cast<Eigen::Index>(nGlobal() + 3 * k);
      double c0, c1, c2, N;
      planeOf(x, o, c0, c1, c2, N);
      for (const Eigen::Vector3d& p : pts[k]) {
        const double r = (p.z() - c0 - c1 * p.x() - c2 * p.y()) / N;  // [m]
        J(row, o) = -1.0 / N * w;
        J(row, o + 1) = (-p.x() / N - r * c1 / (N * N)) * w;
        J(row, o + 2) = (-p.y() / N - r * c2 / (N * N)) * w;
        ++row;
      }
    }
    for (const PlanePosition& pos : positions) {
      for (std::size_t k : pos.planes)
        J(row, static_cast<Eigen::Index>(nGlobal() + 3 * k)) =
            1.0 / (static_cast<double>(pos.planes.size()) * opt.plane_distance_sigma_m);
      ++row;
    }
  }
};

/// Functor in the form Eigen's MINPACK Levenberg-Marquardt expects.
struct LmFunctor : calibration_detail::DynamicLmFunctor {
  const Problem* pb = nullptr;
  int inputs() const { return static_cast<int>(pb->nUnknowns()); }
  int values() const { return static_cast<int>(pb->m); }
  int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& f) const {
    try {
      pb->evaluate(x, f, nullptr);
    } catch (const Error&) {
      f = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(pb->m), 1e6);  // outside the model's domain
    }
    return 0;
  }
  int df(const Eigen::VectorXd& x, Eigen::MatrixXd& J) const {
    pb->jacobian(x, J);
    return 0;
  }
};

std::string lmStatus(int s) {
  switch (s) {
    case Eigen::LevenbergMarquardtSpace::RelativeReductionTooSmall: return "relative reduction of the cost below tolerance";
    case Eigen::LevenbergMarquardtSpace::RelativeErrorTooSmall: return "relative change of the parameters below tolerance";
    case Eigen::LevenbergMarquardtSpace::RelativeErrorAndReductionTooSmall: return "cost and parameters below tolerance";
    case Eigen::LevenbergMarquardtSpace::CosinusTooSmall: return "residuals orthogonal to the Jacobian";
    case Eigen::LevenbergMarquardtSpace::TooManyFunctionEvaluation: return "function evaluation budget exhausted";
    case Eigen::LevenbergMarquardtSpace::FtolTooSmall: return "no further reduction of the cost possible";
    case Eigen::LevenbergMarquardtSpace::XtolTooSmall: return "no further improvement of the parameters possible";
    case Eigen::LevenbergMarquardtSpace::GtolTooSmall: return "residuals orthogonal to the Jacobian (machine precision)";
    default: return "improper input parameters";
  }
}

/// Unit-diagonal scaling of N = J^T J: returns D (1/sqrt(N_ii)) and D N D.
Eigen::MatrixXd scaledNormal(const Eigen::MatrixXd& N, const std::vector<Eigen::Index>& cols, Eigen::VectorXd& D) {
  const Eigen::Index n = static_cast<Eigen::Index>(cols.size());
  Eigen::MatrixXd S(n, n);
  D.resize(n);
  for (Eigen::Index a = 0; a < n; ++a) D(a) = 1.0 / std::sqrt(N(cols[static_cast<std::size_t>(a)], cols[static_cast<std::size_t>(a)]));
  for (Eigen::Index a = 0; a < n; ++a)
    for (Eigen::Index b = 0; b < n; ++b)
      S(a, b) = N(cols[static_cast<std::size_t>(a)], cols[static_cast<std::size_t>(b)]) * D(a) * D(b);
  return S;
}

/// The identifiability rule (see Refinement.hpp). `all` holds every candidate in priority order;
/// N is J^T J over [all..., planes...]. Returns the accepted candidates and fills reasons.
std::vector<RefineParam> identifiable(const std::vector<RefineParam>& all, const Eigen::MatrixXd& N,
                                      const RefineOptions& opt, std::vector<std::string>& reasons) {
  const Eigen::Index ng = static_cast<Eigen::Index>(all.size());
  std::vector<Eigen::Index> nuisance;
  for (Eigen::Index c = ng; c < N.cols(); ++c) nuisance.push_back(c);
  std::vector<RefineParam> accepted;
  std::vector<Eigen::Index> acc_cols;
  reasons.assign(all.size(), "");
  for (Eigen::Index j = 0; j < ng; ++j) {
    if (!(N(j, j) > 0) || !std::isfinite(N(j, j))) {
      reasons[static_cast<std::size_t>(j)] = "no observation depends on it";
      continue;
    }
    std::vector<Eigen::Index> cols = acc_cols;
    cols.push_back(j);
    const Eigen::Index jpos = static_cast<Eigen::Index>(cols.size()) - 1;
    cols.insert(cols.end(), nuisance.begin(), nuisance.end());
    Eigen::VectorXd D;
    const Eigen::MatrixXd S = scaledNormal(N, cols, D);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(S, Eigen::EigenvaluesOnly);
    const double rel = es.eigenvalues()(0) / es.eigenvalues()(es.eigenvalues().size() - 1);
    if (!(rel >= opt.min_relative_eigenvalue)) {
      reasons[static_cast<std::size_t>(j)] = "its column is nearly a combination of the others (relative eigenvalue " +
                                             num(rel) + " < " + num(opt.min_relative_eigenvalue) + ")";
      continue;
    }
    const Eigen::MatrixXd C = S.ldlt().solve(Eigen::MatrixXd::Identity(S.rows(), S.cols()));
    double worst = 0.0;
    std::string with;
    for (Eigen::Index a = 0; a < jpos; ++a) {
      const double c = C(a, jpos) / std::sqrt(C(a, a) * C(jpos, jpos));
      if (std::fabs(c) > std::fabs(worst)) {
        worst = c;
        with = toString(accepted[static_cast<std::size_t>(a)]);
      }
    }
    if (std::fabs(worst) > opt.max_abs_correlation) {
      reasons[static_cast<std::size_t>(j)] =
          "correlation " + num(worst) + " with " + with + " exceeds " + num(opt.max_abs_correlation);
      continue;
    }
    accepted.push_back(all[static_cast<std::size_t>(j)]);
    acc_cols.push_back(j);
  }
  return accepted;
}

Eigen::VectorXd startVector(const Problem& pb, const ScannerParams& start, const Eigen::VectorXd& planes0) {
  Eigen::VectorXd x(static_cast<Eigen::Index>(pb.nUnknowns()));
  for (std::size_t j = 0; j < pb.free.size(); ++j) x(static_cast<Eigen::Index>(j)) = getParam(start, pb.free[j]);
  x.tail(planes0.size()) = planes0;
  return x;
}

}  // namespace

RefineResult refineCalibration(const std::vector<FovTarget>& targets, const std::vector<PlaneObservation>& planes,
                               const ScannerParams& start, const RefineOptions& options) {
  const std::string who = "calibration refinement";
  if (!(options.pixel_sigma_px > 0) || !(options.range_sigma_m > 0) || !(options.plane_distance_sigma_m > 0) ||
      !(options.survey_sigma_m >= 0) || !std::isfinite(options.survey_sigma_m))
    throw InputError(who + ": sigmas must be > 0 (survey_sigma_m >= 0)");
  if (options.samples_per_plane < 3) throw InputError(who + ": samples_per_plane must be at least 3");
  std::vector<RefineParam> candidates;
  for (RefineParam p : allRefineParams())  // priority order, duplicates dropped
    if (std::find(options.candidates.begin(), options.candidates.end(), p) != options.candidates.end())
      candidates.push_back(p);
  if (candidates.empty()) throw InputError(who + ": no candidate parameters to estimate");
  for (std::size_t i = 0; i < targets.size(); ++i) {
    const FovTarget& t = targets[i];
    const std::string name = "target " + (t.id.empty() ? "#" + std::to_string(i) : "'" + t.id + "'");
    if (!t.position_m.allFinite() || !std::isfinite(t.row) || !std::isfinite(t.col) ||
        std::isinf(t.range_units))
      throw InputError(who + ": " + name + " has a non-finite position, pixel or range");
    if (!(t.position_m.z() > 0)) throw InputError(who + ": " + name + " is behind the scanner (expected z > 0)");
  }
  const ScannerModel start_model(start);
  // A whole-unit range also carries its rounding error (variance 1/12 unit^2), here in metres at
  // the starting delta, as the range residuals are.
  const double rounding_m2 = kRoundingVarianceUnits2 * start.range_unit_m * start.range_unit_m;

  // Problem with every candidate free (for the rule) and the sampled plane pixels.
  Problem pb;
  pb.base = start;
  pb.free = candidates;
  pb.targets = &targets;
  pb.opt = options;
  pb.delta_ref = start.range_unit_m;
  // Per-target sigmas: pixel (or range) noise and the survey noise seen across (or along) the ray.
  {
    const double col_rad = start.h_fov_rad / (start.angle_step == AngleStep::Intervals ? start.cols - 1 : start.cols);
    const double row_rad = start.v_fov_rad / (start.angle_step == AngleStep::Intervals ? start.rows - 1 : start.rows);
    for (const FovTarget& t : targets) {
      const double across = options.survey_sigma_m / t.position_m.norm();  // [rad]
      const bool whole = std::isfinite(t.range_units) && t.range_units == std::floor(t.range_units);
      pb.target_sigma.emplace_back(std::hypot(options.pixel_sigma_px, across / col_rad),
                                   std::hypot(options.pixel_sigma_px, across / row_rad),
                                   std::sqrt(options.range_sigma_m * options.range_sigma_m +
                                             options.survey_sigma_m * options.survey_sigma_m +
                                             (whole ? rounding_m2 : 0.0)));
    }
  }
  Eigen::VectorXd planes0(static_cast<Eigen::Index>(3 * planes.size()));
  std::vector<std::vector<std::size_t>> sampled;  // per plane: the sampled pixel indices
  for (std::size_t k = 0; k < planes.size(); ++k) {
    const PlaneObservation& po = planes[k];
    const std::string where = po.name.empty() ? "plane image #" + std::to_string(k) : po.name;
    po.image.checkConsistent(where);
    checkImageSize(po.image.rows, po.image.cols, start, where + ": image");
    // Valid pixels in row-major order; take samples_per_plane of them evenly spaced in that list.
    std::vector<std::size_t> valid;
    for (std::size_t i = 0; i < po.image.size(); ++i)
      if (po.image.valid[i] && std::isfinite(po.image.range[i])) valid.push_back(i);
    if (valid.size() < 3) throw DegenerateError(where + ": fewer than 3 valid pixels");
    const std::size_t take = std::min(valid.size(), static_cast<std::size_t>(options.samples_per_plane));
    std::vector<std::size_t> taken;
    std::vector<PlanePixel> px;
    std::vector<Eigen::Vector3d> pts;
    std::vector<double> ranges;
    for (std::size_t s = 0; s < take; ++s) {
      const std::size_t i = valid[(2 * s + 1) * valid.size() / (2 * take)];
      const int r = static_cast<int>(i / static_cast<std::size_t>(po.image.cols));
      const int c = static_cast<int>(i % static_cast<std::size_t>(po.image.cols));
      taken.push_back(i);
      px.push_back({static_cast<double>(r), static_cast<double>(c), po.image.range[i]});
      pts.push_back(start_model.toPoint(r, c, po.image.range[i]));
      ranges.push_back(po.image.range[i]);
    }
    const Plane pl = fitPlaneLeastSquares(pts);
    if (!(std::fabs(pl.normal.z()) > 0.2))
      throw InputError(where + ": the plane does not face the scanner (normal z component " + num(pl.normal.z()) +
                       ", expected |n_z| > 0.2)");
    const Eigen::Index o = static_cast<Eigen::Index>(3 * k);
    planes0(o) = pl.d / pl.normal.z();
    planes0(o + 1) = -pl.normal.x() / pl.normal.z();
    planes0(o + 2) = -pl.normal.y() / pl.normal.z();
    pb.pixels.push_back(std::move(px));
    // Raw ranges in whole units add their rounding error to the range noise.
    pb.plane_sigma_m.push_back(std::sqrt(options.range_sigma_m * options.range_sigma_m +
                                         (allIntegers(ranges) ? rounding_m2 : 0.0)));
    sampled.push_back(std::move(taken));
    if (std::isinf(po.distance_m)) throw InputError(where + ": distance_m is infinite");
    if (std::isfinite(po.distance_m)) {  // images with equal distances: one position
      auto pos = std::find_if(pb.positions.begin(), pb.positions.end(),
                              [&](const PlanePosition& q) { return q.distance_m == po.distance_m; });
      if (pos == pb.positions.end()) pos = pb.positions.insert(pb.positions.end(), PlanePosition{po.distance_m, {}});
      pos->planes.push_back(k);
    }
  }
  pb.layout();
  if (pb.m <= pb.nUnknowns())
    throw DegenerateError(who + ": " + std::to_string(pb.m) + " residuals for " + std::to_string(pb.nUnknowns()) +
                          " unknowns (expected more residuals than unknowns)");

  RefineResult res;
  auto normalAt = [&](const std::vector<RefineParam>& free, const ScannerParams& at, const Eigen::VectorXd& pl,
                      Eigen::VectorXd* f_out) {
    Problem q = pb;
    q.free = free;
    q.layout();
    const Eigen::VectorXd x = startVector(q, at, pl);
    Eigen::MatrixXd J;
    q.jacobian(x, J);
    if (f_out) q.evaluate(x, *f_out, nullptr);
    return Eigen::MatrixXd(J.transpose() * J);
  };

  // Rule at the start; solve; rule at the solution; re-solve if the held set changed.
  std::vector<std::string> reasons;
  Eigen::VectorXd f0;
  std::vector<RefineParam> free = identifiable(candidates, normalAt(candidates, start, planes0, &f0), options, reasons);
  res.cost_start = 0.5 * f0.squaredNorm();
  Eigen::VectorXd x;
  Problem solved;
  for (int pass = 0; pass < 3; ++pass) {
    if (free.empty()) throw DegenerateError(who + ": the data cannot determine any of the candidate parameters");
    solved = pb;
    solved.free = free;
    solved.layout();
    x = startVector(solved, start, planes0);
    LmFunctor functor;
    functor.pb = &solved;
    Eigen::LevenbergMarquardt<LmFunctor> lm(functor);
    lm.parameters.maxfev = options.max_function_evaluations;
    lm.parameters.xtol = options.tolerance;
    lm.parameters.ftol = options.tolerance;
    const int status = lm.minimize(x);
    ++res.solves;
    res.function_evaluations = static_cast<int>(lm.nfev);
    res.status = lmStatus(status);
    res.converged = status >= 1 && status <= 4;
    if (status >= 6 && status <= 8) res.converged = true;  // at machine precision
    const ScannerParams at = solved.paramsOf(x);
    std::vector<std::string> again;
    const std::vector<RefineParam> free2 =
        identifiable(candidates, normalAt(candidates, at, x.tail(planes0.size()), nullptr), options, again);
    if (free2 == free || pass == 2) break;  // stable (or out of passes: keep what was solved)
    free = free2;
    reasons = again;
  }

  // Covariance s^2 (J^T J)^-1 at the solution.
  Eigen::MatrixXd J;
  solved.jacobian(x, J);
  Eigen::VectorXd f;
  solved.evaluate(x, f, nullptr);
  res.cost_final = 0.5 * f.squaredNorm();
  res.residuals = solved.m;
  res.unknowns = solved.nUnknowns();
  const double s2 = f.squaredNorm() / static_cast<double>(solved.m - solved.nUnknowns());
  res.sigma0 = std::sqrt(s2);
  const Eigen::MatrixXd N = J.transpose() * J;
  std::vector<Eigen::Index> cols(static_cast<std::size_t>(N.cols()));
  for (Eigen::Index c = 0; c < N.cols(); ++c) cols[static_cast<std::size_t>(c)] = c;
  Eigen::VectorXd D;
  const Eigen::MatrixXd S = scaledNormal(N, cols, D);
  const Eigen::MatrixXd Si = S.ldlt().solve(Eigen::MatrixXd::Identity(S.rows(), S.cols()));
  const Eigen::MatrixXd C = D.asDiagonal() * Si * D.asDiagonal();  // (J^T J)^-1
  const Eigen::MatrixXd cov = s2 * C;
  const Eigen::Index ng = static_cast<Eigen::Index>(free.size());

  // Per observation group: chi^2 and redundancy r_g = m_g - trace((J^T J)^-1 J_g^T J_g), so that
  // chi^2 / r_g estimates that group's variance factor (about 1 when its sigmas are right).
  {
    std::vector<std::vector<Eigen::Index>> rows(4);  // target pixels, target ranges, plane points, distances
    Eigen::Index i = 0;
    for (const FovTarget& t : targets) {
      rows[0].push_back(i++);
      rows[0].push_back(i++);
      if (std::isfinite(t.range_units)) rows[1].push_back(i++);
    }
    for (const std::vector<PlanePixel>& px : solved.pixels)
      for (std::size_t q = 0; q < px.size(); ++q) rows[2].push_back(i++);
    for (std::size_t q = 0; q < solved.positions.size(); ++q) rows[3].push_back(i++);
    const char* names[] = {"target pixels", "target ranges", "plane points", "plane distances"};
    for (std::size_t g = 0; g < rows.size(); ++g) {
      if (rows[g].empty()) continue;
      RefineGroup grp;
      grp.name = names[g];
      grp.residuals = rows[g].size();
      const Eigen::MatrixXd Jg = J(rows[g], Eigen::all);
      for (const Eigen::Index r : rows[g]) grp.chi2 += f(r) * f(r);
      grp.redundancy = static_cast<double>(rows[g].size()) - (C * (Jg.transpose() * Jg)).trace();
      grp.variance_factor = grp.redundancy > 0 ? grp.chi2 / grp.redundancy : 0.0;
      res.groups.push_back(grp);
    }
  }
  res.covariance = cov.topLeftCorner(ng, ng);
  res.correlation.resize(ng, ng);
  for (Eigen::Index a = 0; a < ng; ++a)
    for (Eigen::Index b = 0; b < ng; ++b) res.correlation(a, b) = cov(a, b) / std::sqrt(cov(a, a) * cov(b, b));

  res.params = solved.paramsOf(x);
  res.estimated = free;
  for (std::size_t j = 0; j < candidates.size(); ++j) {
    RefinedParameter rp;
    rp.which = candidates[j];
    rp.name = toString(rp.which);
    rp.unit = unitOf(rp.which);
    rp.start = getParam(start, rp.which);
    rp.value = getParam(res.params, rp.which);
    const auto it = std::find(free.begin(), free.end(), rp.which);
    rp.estimated = it != free.end();
    if (rp.estimated) {
      const Eigen::Index a = it - free.begin();
      rp.sigma = std::sqrt(cov(a, a));
    } else {
      rp.held_reason = reasons[j];
    }
    res.parameters.push_back(rp);
  }

  // Residual summaries in physical units.
  const double to_m = res.params.range_unit_m / solved.delta_ref;  // undo the delta_ref / delta scaling
  double sp = 0, sr = 0, sl = 0;
  std::size_t np = 0, nr = 0, nl = 0;
  Eigen::Index i = 0;
  for (std::size_t k = 0; k < targets.size(); ++k) {
    const Eigen::Vector3d& sig = solved.target_sigma[k];
    for (int q = 0; q < 2; ++q, ++i) sp += std::pow(f(i) * sig(q), 2);
    np += 1;
    if (std::isfinite(targets[k].range_units)) {
      sr += std::pow(f(i++) * sig(2) * to_m, 2);
      ++nr;
    }
  }
  for (std::size_t k = 0; k < planes.size(); ++k) {
    double sk = 0;
    for (std::size_t q = 0; q < solved.pixels[k].size(); ++q, ++i) sk += std::pow(f(i) * solved.plane_sigma_m[k] * to_m, 2);
    sl += sk;
    nl += solved.pixels[k].size();
    RefinedPlane rpl;
    rpl.name = planes[k].name;
    const Eigen::Index o = static_cast<Eigen::Index>(ng + 3 * static_cast<Eigen::Index>(k));
    const double Nn = std::sqrt(1.0 + x(o + 1) * x(o + 1) + x(o + 2) * x(o + 2));
    rpl.plane.normal = Eigen::Vector3d(-x(o + 1), -x(o + 2), 1.0) / Nn;
    rpl.plane.d = x(o) / Nn;
    rpl.points = static_cast<int>(solved.pixels[k].size());
    rpl.rms_m = std::sqrt(sk / static_cast<double>(std::max<std::size_t>(1, solved.pixels[k].size())));
    rpl.samples = sampled[k];
    res.planes.push_back(rpl);
  }
  res.rms_pixel_px = np ? std::sqrt(sp / static_cast<double>(np)) : 0.0;  // per target (hypot of row, col)
  res.rms_target_range_m = nr ? std::sqrt(sr / static_cast<double>(nr)) : 0.0;
  res.rms_plane_m = nl ? std::sqrt(sl / static_cast<double>(nl)) : 0.0;

  return res;
}

}  // namespace rangenav
