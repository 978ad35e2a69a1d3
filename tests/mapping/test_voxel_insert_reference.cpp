// Scan insertion against an independent reference on seeded random beams: the reference walks
// each beam by listing every face crossing time directly ((face - q0) / d per face, not the
// incremental crossing times of the Amanatides-Woo walk), sorts them, groups equal times with
// the documented edge/corner convention, and replays the documented fusion rule per voxel. The
// grid must agree voxel for voxel (state and log-odds) and count for count, with every walk
// kernel the CPU has (scalar, AVX2, AVX-512), on one thread and on several.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <map>
#include <cmath>
#include <random>
#include <set>
#include <vector>

#include "mapping/VoxelGrid.hpp"

using namespace rangenav;

namespace {

struct RefWalk {
  std::vector<std::size_t> visits;  ///< linear indices in visit order (one per visit)
  bool touched = false;
};

/// Voxels of the segment q0 -> q1 (grid units), clipped to [0, dims).
RefWalk referenceWalk(const Eigen::Vector3d& q0, const Eigen::Vector3d& q1, const Eigen::Vector3i& dims) {
  RefWalk w;
  const Eigen::Vector3d d = q1 - q0;
  double t0 = 0.0, t1 = 1.0;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {
      if (q0[a] < 0.0 || q0[a] >= dims[a]) return w;
      continue;
    }
    const double ta = (0.0 - q0[a]) / d[a], tb = (dims[a] - q0[a]) / d[a];
    t0 = std::max(t0, std::min(ta, tb));
    t1 = std::min(t1, std::max(ta, tb));
  }
  if (t0 > t1) return w;
  w.touched = true;
  int v[3], e[3];
  for (int a = 0; a < 3; ++a) {
    const double s = t0 == 0.0 ? q0[a] : q0[a] + t0 * d[a];
    const double f = t1 == 1.0 ? q1[a] : q0[a] + t1 * d[a];
    v[a] = std::clamp(static_cast<int>(std::floor(s)), 0, dims[a] - 1);
    e[a] = std::clamp(static_cast<int>(std::floor(f)), 0, dims[a] - 1);
  }
  struct Event {
    double t;
    int axis, dir;
  };
  std::vector<Event> ev;
  for (int a = 0; a < 3; ++a) {
    if (d[a] > 0)
      for (int f = v[a] + 1; f <= e[a]; ++f) ev.push_back({(f - q0[a]) / d[a], a, +1});
    else if (d[a] < 0)
      for (int f = v[a]; f > e[a]; --f) ev.push_back({(f - q0[a]) / d[a], a, -1});
  }
  std::stable_sort(ev.begin(), ev.end(), [](const Event& x, const Event& y) { return x.t < y.t; });
  auto lin = [&] {
    return static_cast<std::size_t>(v[0]) +
           static_cast<std::size_t>(dims[0]) * (static_cast<std::size_t>(v[1]) + static_cast<std::size_t>(dims[1]) * v[2]);
  };
  w.visits.push_back(lin());
  for (std::size_t g = 0; g < ev.size();) {
    std::size_t h = g;
    while (h < ev.size() && ev[h].t == ev[g].t) ++h;
    bool up = false, down = false;
    for (std::size_t x = g; x < h; ++x) (ev[x].dir > 0 ? up : down) = true;
    for (std::size_t x = g; x < h; ++x)
      if (ev[x].dir > 0) ++v[ev[x].axis];
    if (up && down) w.visits.push_back(lin());  // the crossing point's own voxel
    for (std::size_t x = g; x < h; ++x)
      if (ev[x].dir < 0) --v[ev[x].axis];
    w.visits.push_back(lin());
    g = h;
  }
  return w;
}

/// The documented fusion rule on per-voxel log-odds (NaN = never observed).
struct ReferenceGrid {
  VoxelGridConfig cfg;
  Eigen::Vector3i dims;
  std::vector<float> l;
  std::vector<bool> seen;
  ScanInsertResult last;

  explicit ReferenceGrid(const VoxelGridConfig& c, const Eigen::Vector3i& d) : cfg(c), dims(d) {
    l.assign(static_cast<std::size_t>(d.prod()), 0.0f);
    seen.assign(l.size(), false);
  }

  /// Observed voxels at the upper and at the lower log-odds clamp.
  std::pair<std::size_t, std::size_t> clampedCounts() const {
    std::size_t hi = 0, lo = 0;
    for (std::size_t i = 0; i < l.size(); ++i) {
      hi += seen[i] && l[i] == cfg.clamp_max_log_odds;
      lo += seen[i] && l[i] == cfg.clamp_min_log_odds;
    }
    return {hi, lo};
  }

  void insert(const std::vector<Eigen::Vector3d>& pts, const std::vector<Eigen::Vector3d>& origins, double max_range) {
    ScanInsertResult r;
    r.beams = pts.size();
    std::set<std::size_t> hit, pass;
    for (std::size_t b = 0; b < pts.size(); ++b) {
      Eigen::Vector3d p = pts[b];
      const Eigen::Vector3d o = origins[b];
      if (!p.allFinite() || !o.allFinite()) {
        ++r.skipped_invalid;
        continue;
      }
      const double len = (p - o).norm();
      bool has_hit = true;
      if (len > max_range) {
        p = o + (p - o) * (max_range / len);
        ++r.truncated;
        has_hit = false;
      }
      const Eigen::Vector3d q0 = (o - cfg.origin_m) / cfg.resolution_m, q1 = (p - cfg.origin_m) / cfg.resolution_m;
      const RefWalk w = referenceWalk(q0, q1, dims);
      if (!w.touched) ++r.outside_box;
      r.voxels_traversed += w.visits.size();
      pass.insert(w.visits.begin(), w.visits.end());
      if (has_hit && (q1.array() >= 0.0).all() && (q1.array() < dims.cast<double>().array()).all()) {
        ++r.hits;
        const Eigen::Vector3i v = q1.array().floor().cast<int>();
        hit.insert(static_cast<std::size_t>(v.x() + dims.x() * (v.y() + dims.y() * v.z())));
      }
    }
    for (std::size_t i : hit) {
      l[i] = std::min(l[i] + cfg.hit_log_odds, cfg.clamp_max_log_odds);
      seen[i] = true;
    }
    for (std::size_t i : pass) {
      if (hit.count(i)) continue;
      l[i] = std::max(l[i] + cfg.miss_log_odds, cfg.clamp_min_log_odds);
      seen[i] = true;
    }
    r.voxels_hit = hit.size();
    r.voxels_missed = pass.size() - std::count_if(pass.begin(), pass.end(), [&](std::size_t i) { return hit.count(i) > 0; });
    last = r;
  }
};

struct Scan {
  OrganizedCloud cloud;
  std::vector<Eigen::Vector3d> origins;
  std::vector<Eigen::Vector3d> points;  ///< the cloud's points as doubles (what the grid reads)
};

/// Random beams: origins inside and around the box, random points (some outside the box, some
/// NaN), plus beams on lattice values along axes, face diagonals and space diagonals (exact
/// edge and corner crossings; res and origin are binary fractions so grid coordinates are exact).
Scan randomScan(std::mt19937& rng, const VoxelGridConfig& c, std::size_t n) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::uniform_int_distribution<int> kind(0, 9);
  Scan s;
  const Eigen::Vector3d lo = c.origin_m, size = c.size_m;
  auto inBox = [&](double margin) {
    return Eigen::Vector3d(lo.x() - margin * size.x() + (1 + 2 * margin) * size.x() * u(rng),
                           lo.y() - margin * size.y() + (1 + 2 * margin) * size.y() * u(rng),
                           lo.z() - margin * size.z() + (1 + 2 * margin) * size.z() * u(rng));
  };
  const Eigen::Vector3d shared = inBox(0.0);
  for (std::size_t b = 0; b < n; ++b) {
    Eigen::Vector3d o, p;
    const int k = kind(rng);
    if (k <= 5) {  // generic beams from one shared origin or from anywhere
      o = k <= 2 ? shared : inBox(0.2);
      p = inBox(0.3);
    } else if (k <= 8) {  // lattice beams with ties
      const double res = c.resolution_m;
      // at most 6 cells along a diagonal: shorter than any max range used here, so these beams are never
      // truncated (a truncated end is rounded and the beam passes within ~1e-15 voxel of the edges, where
      // the result depends on rounding; see VoxelGrid.hpp)
      std::uniform_int_distribution<int> cell(0, 7), len(1, 6), sgn(-1, 1), half(0, 1);
      o = lo + res * Eigen::Vector3d(cell(rng) + 0.5 * half(rng), cell(rng) + 0.5 * half(rng), cell(rng) + 0.5 * half(rng));
      Eigen::Vector3i dir(sgn(rng), sgn(rng), sgn(rng));
      if (dir == Eigen::Vector3i::Zero()) dir.x() = 1;
      p = o + res * len(rng) * dir.cast<double>() * (half(rng) ? 1.0 : 0.5);
    } else {  // no return
      o = shared;
      p = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    }
    const CloudPoint cp{static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()), 0.0f};
    s.cloud.points.push_back(cp);
    s.points.emplace_back(cp.x, cp.y, cp.z);
    s.origins.push_back(o);
  }
  s.cloud.rows = 1;
  s.cloud.cols = static_cast<int>(n);
  return s;
}

void expectSameGrid(const VoxelGrid& g, const ReferenceGrid& ref) {
  std::size_t state_mismatch = 0, lo_mismatch = 0;
  for (int k = 0; k < g.dims().z(); ++k)
    for (int j = 0; j < g.dims().y(); ++j)
      for (int i = 0; i < g.dims().x(); ++i) {
        const Eigen::Vector3i v(i, j, k);
        const std::size_t idx = g.index(v);
        const VoxelState want = !ref.seen[idx] ? VoxelState::Unknown
                                               : (ref.l[idx] >= ref.cfg.occupied_threshold_log_odds ? VoxelState::Occupied
                                                                                                    : VoxelState::Empty);
        if (g.state(v) != want) ++state_mismatch;
        if (g.logOdds(v) != ref.l[idx]) ++lo_mismatch;
      }
  EXPECT_EQ(state_mismatch, 0u);
  EXPECT_EQ(lo_mismatch, 0u);
}

/// The counts of what the rays did (not of the beams given: a discretized insertion's reference
/// is fed its rays, one per endpoint voxel).
/// visits = false: voxels_traversed left out (the tiles count a covered beam's visits as 1 + the
/// faces it crosses).
void expectSameRayCounts(const ScanInsertResult& a, const ScanInsertResult& b, bool visits = true) {
  EXPECT_EQ(a.truncated, b.truncated);
  EXPECT_EQ(a.outside_box, b.outside_box);
  EXPECT_EQ(a.hits, b.hits);
  if (visits) {
    EXPECT_EQ(a.voxels_traversed, b.voxels_traversed);
  }
  EXPECT_EQ(a.voxels_hit, b.voxels_hit);
  EXPECT_EQ(a.voxels_missed, b.voxels_missed);
}

/// What two insertions of the same scan must share whichever path ran (voxels_traversed aside).
void expectSameOutcome(const ScanInsertResult& a, const ScanInsertResult& b) {
  EXPECT_EQ(a.skipped_invalid, b.skipped_invalid);
  expectSameRayCounts(a, b, false);
}

/// The voxels whose log-odds differ between two grids of one configuration.
std::size_t logOddsDiffer(const VoxelGrid& a, const VoxelGrid& b) {
  std::size_t differ = 0;
  for (int k = 0; k < a.dims().z(); ++k)
    for (int j = 0; j < a.dims().y(); ++j)
      for (int i = 0; i < a.dims().x(); ++i) differ += a.logOdds({i, j, k}) != b.logOdds({i, j, k});
  return differ;
}

void expectSameCounts(const ScanInsertResult& a, const ScanInsertResult& b) {
  EXPECT_EQ(a.beams, b.beams);
  EXPECT_EQ(a.skipped_invalid, b.skipped_invalid);
  expectSameRayCounts(a, b);
}

struct Variant {
  VoxelWalkKernel kernel;
  std::size_t threads;
};

class InsertReference : public ::testing::TestWithParam<Variant> {
protected:
  void SetUp() override {
    if (!voxelWalkKernelSupported(GetParam().kernel))
      GTEST_SKIP() << "this CPU has no " << toString(GetParam().kernel) << " walk";
  }
};

}  // namespace

TEST_P(InsertReference, RandomBeamsMatchTheReferenceVoxelForVoxel) {
  const Variant var = GetParam();
  VoxelGridConfig c;
  c.origin_m = Eigen::Vector3d(-1.0, -0.5, -0.25);
  c.size_m = Eigen::Vector3d(2.875, 2.125, 1.375);  // 23 x 17 x 11 voxels
  c.resolution_m = 0.125;
  VoxelGrid g(c);
  ASSERT_EQ(g.dims(), Eigen::Vector3i(23, 17, 11));
  ReferenceGrid ref(c, g.dims());
  std::mt19937 rng(20261214);
  for (int scan = 0; scan < 4; ++scan) {
    const Scan s = randomScan(rng, c, 5000 + 37 * scan);  // several chunks, a ragged last lane group
    ScanInsertOptions o;
    o.threads = var.threads;
    o.kernel = var.kernel;
    o.max_range_m = scan % 2 ? 1.7 : std::numeric_limits<double>::infinity();
    const ScanInsertResult r = g.insertScan(s.cloud, s.origins, o);
    if (var.kernel != VoxelWalkKernel::Auto) {
      EXPECT_EQ(r.kernel, var.kernel);
    }
    ref.insert(s.points, s.origins, o.max_range_m);
    SCOPED_TRACE("scan " + std::to_string(scan));
    expectSameCounts(r, ref.last);
    expectSameGrid(g, ref);
    EXPECT_GT(r.voxels_hit, 100u);
    EXPECT_GT(r.voxels_missed, 500u);
  }
}

TEST_P(InsertReference, SingleOriginFanMatchesTheReference) {
  // One origin and long beams (the benchmark's shape) on a larger, non-binary grid.
  const Variant var = GetParam();
  VoxelGridConfig c;
  c.origin_m = Eigen::Vector3d(-3.5, -3.0, -0.5);
  c.size_m = Eigen::Vector3d(8.0, 6.5, 3.5);
  c.resolution_m = 0.1;
  VoxelGrid g(c);
  ReferenceGrid ref(c, g.dims());
  std::mt19937 rng(7);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::uniform_real_distribution<double> len(0.5, 9.0);
  Scan s;
  const Eigen::Vector3d o(0.125, 0.25, 1.0);
  for (int b = 0; b < 20000; ++b) {
    const Eigen::Vector3d p = o + len(rng) * Eigen::Vector3d(nd(rng), nd(rng), nd(rng)).normalized();
    const CloudPoint cp{static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()), 0.0f};
    s.cloud.points.push_back(cp);
    s.points.emplace_back(cp.x, cp.y, cp.z);
    s.origins.push_back(o);
  }
  s.cloud.rows = 1;
  s.cloud.cols = static_cast<int>(s.points.size());
  ScanInsertOptions opt;
  opt.threads = var.threads;
  opt.kernel = var.kernel;
  const ScanInsertResult r = g.insertScan(s.cloud, o, opt);
  ref.insert(s.points, s.origins, opt.max_range_m);
  expectSameCounts(r, ref.last);
  expectSameGrid(g, ref);
}

/// The rays of InsertMode::Discretized built the documented way, independently of the grid: beams
/// grouped by the voxel their point lies in (std::map), the first beam of a group giving the
/// origin, the ray ending at that voxel's centre; beams ending outside the box (or not finite)
/// kept as they are.
Scan discretizedRays(const Scan& s, const VoxelGridConfig& c, const Eigen::Vector3i& dims, std::size_t& invalid) {
  Scan out;
  std::map<std::array<int, 3>, bool> seen;
  invalid = 0;
  for (std::size_t b = 0; b < s.points.size(); ++b) {
    const Eigen::Vector3d& p = s.points[b];
    if (!p.allFinite() || !s.origins[b].allFinite()) {
      ++invalid;
      continue;
    }
    const Eigen::Vector3d q = (p - c.origin_m) / c.resolution_m;
    Eigen::Vector3d e = p;
    if ((q.array() >= 0.0).all() && (q.array() < dims.cast<double>().array()).all()) {
      const std::array<int, 3> key{static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())),
                                   static_cast<int>(std::floor(q.z()))};
      if (!seen.emplace(key, true).second) continue;
      e = c.origin_m + c.resolution_m * Eigen::Vector3d(key[0] + 0.5, key[1] + 0.5, key[2] + 0.5);
    }
    out.points.push_back(e);
    out.origins.push_back(s.origins[b]);
  }
  return out;
}

TEST_P(InsertReference, DiscretizedMatchesTheReferenceOnEndpointVoxelCentres) {
  const Variant var = GetParam();
  VoxelGridConfig c;
  c.origin_m = Eigen::Vector3d(-1.0, -0.5, -0.25);
  c.size_m = Eigen::Vector3d(2.875, 2.125, 1.375);  // 23 x 17 x 11 voxels, binary fractions: exact grid units
  c.resolution_m = 0.125;
  VoxelGrid g(c);
  ReferenceGrid ref(c, g.dims());
  std::mt19937 rng(99);
  for (int scan = 0; scan < 3; ++scan) {
    const Scan s = randomScan(rng, c, 6000 + 101 * scan);
    ScanInsertOptions o;
    o.threads = var.threads;
    o.kernel = var.kernel;
    o.mode = InsertMode::Discretized;
    o.max_range_m = scan == 1 ? 1.3 : std::numeric_limits<double>::infinity();
    const ScanInsertResult r = g.insertScan(s.cloud, s.origins, o);
    std::size_t invalid = 0;
    const Scan rays = discretizedRays(s, c, g.dims(), invalid);
    ref.insert(rays.points, rays.origins, o.max_range_m);
    SCOPED_TRACE("scan " + std::to_string(scan));
    EXPECT_EQ(r.beams, s.points.size());
    EXPECT_EQ(r.skipped_invalid, invalid);
    EXPECT_EQ(r.rays, rays.points.size());
    EXPECT_LT(r.rays + 500, s.points.size() - invalid);  // beams share endpoint voxels
    EXPECT_EQ(r.truncated, ref.last.truncated);
    EXPECT_EQ(r.outside_box, ref.last.outside_box);
    EXPECT_EQ(r.hits, ref.last.hits);
    EXPECT_EQ(r.voxels_traversed, ref.last.voxels_traversed);
    EXPECT_EQ(r.voxels_hit, ref.last.voxels_hit);
    EXPECT_EQ(r.voxels_missed, ref.last.voxels_missed);
    expectSameGrid(g, ref);
    EXPECT_GT(r.voxels_hit, 100u);
  }
}

TEST_P(InsertReference, GroupsOfVeryDifferentLengthsMatchTheReference) {
  // The lane walks take the beams in groups of consecutive ones (8 for AVX2) and step a group
  // until its longest walk ends, so here every group mixes one long beam with single-voxel
  // walks, one-step walks, short edge and corner crossings and no-returns; the count leaves a
  // ragged last group. Walks that end first must neither move nor mark anything more.
  const Variant var = GetParam();
  VoxelGridConfig c;
  c.origin_m = Eigen::Vector3d(-1.0, -0.5, -0.25);
  c.size_m = Eigen::Vector3d(2.875, 2.125, 1.375);  // 23 x 17 x 11 voxels, binary fractions: exact grid units
  c.resolution_m = 0.125;
  VoxelGrid g(c);
  ReferenceGrid ref(c, g.dims());
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::uniform_int_distribution<int> cell(1, 9);
  const double res = c.resolution_m;
  Scan s;
  const std::size_t n = 8 * 173 + 5;
  for (std::size_t b = 0; b < n; ++b) {
    const Eigen::Vector3d corner = c.origin_m + res * Eigen::Vector3d(cell(rng), cell(rng), cell(rng));
    Eigen::Vector3d o = corner + res * Eigen::Vector3d(0.25 + 0.5 * u(rng), 0.25 + 0.5 * u(rng), 0.25 + 0.5 * u(rng));
    Eigen::Vector3d p;
    switch ((b * 5 + b / 8) % 8) {  // the slot of the beam in its group changes from group to group
      case 0:  // long: across the box
        p = c.origin_m + Eigen::Vector3d(c.size_m.x() * (0.9 + 0.09 * u(rng)), c.size_m.y() * u(rng), c.size_m.z() * u(rng));
        o = c.origin_m + Eigen::Vector3d(0.05 * c.size_m.x(), c.size_m.y() * u(rng), c.size_m.z() * u(rng));
        break;
      case 1:  // one voxel
      case 2: p = corner + res * Eigen::Vector3d(0.1 + 0.8 * u(rng), 0.1 + 0.8 * u(rng), 0.1 + 0.8 * u(rng)); break;
      case 3:  // one step
        p = corner + res * Eigen::Vector3d(1.5, 0.1 + 0.8 * u(rng), 0.1 + 0.8 * u(rng));
        o.y() = p.y(), o.z() = p.z();
        break;
      case 4:  // a face diagonal through voxel edges, up in x and down in y (a mixed tie)
        o = corner + res * Eigen::Vector3d(0.5, 0.5, 0.5);
        p = o + res * 2.0 * Eigen::Vector3d(1.0, -1.0, 0.0);
        break;
      case 5:  // a space diagonal through voxel corners
        o = corner + res * Eigen::Vector3d(0.5, 0.5, 0.5);
        p = o + res * 3.0 * Eigen::Vector3d(-1.0, 1.0, 1.0);
        break;
      case 6: p = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()); break;  // no return
      default: p = o + res * Eigen::Vector3d(4.0 * u(rng) - 2.0, 4.0 * u(rng) - 2.0, 4.0 * u(rng) - 2.0); break;
    }
    const CloudPoint cp{static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()), 0.0f};
    s.cloud.points.push_back(cp);
    s.points.emplace_back(cp.x, cp.y, cp.z);
    s.origins.push_back(o);
  }
  s.cloud.rows = 1;
  s.cloud.cols = static_cast<int>(n);
  ScanInsertOptions o;
  o.threads = var.threads;
  o.kernel = var.kernel;
  for (int scan = 0; scan < 2; ++scan) {
    const ScanInsertResult r = g.insertScan(s.cloud, s.origins, o);
    ref.insert(s.points, s.origins, o.max_range_m);
    SCOPED_TRACE("scan " + std::to_string(scan));
    expectSameCounts(r, ref.last);
    expectSameGrid(g, ref);
  }
  EXPECT_GT(ref.last.voxels_traversed, 20 * n / 8);  // the long beams are long
}

namespace {

/// An organized scan and, for the insertScan overload with T_world_sensor, its beams in the
/// sensor frame.
struct OrganizedScan {
  Scan world;                                 ///< cloud and origins as the grid reads them (world frame)
  OrganizedCloud sensor_cloud;                ///< with T: the cloud in the sensor frame
  std::vector<Eigen::Vector3d> sensor_origins;  ///< with T: the origins in the sensor frame
};

/// An organized scan (rows x cols, row-major) of a fan from near `o`, with fine angular steps so
/// that neighbouring beams, along a row and from row to row, mostly end in the same voxel (the
/// shape the grouping pass of Discretized mode skips through), and with the edge cases that
/// pass must keep apart: a block and scattered pixels of no return (NaN), infinite coordinates,
/// beams leaving the box (runs of them where the fan looks out), exact duplicates of the
/// previous pixel and of the pixel one row up, single-voxel beams, and (bad_origins) beams
/// whose origin is not finite, some of them the first beam of their voxel. With T, the same
/// beams are also given in the sensor frame of T, and `world` holds what the grid computes
/// from those (R * v + t in doubles).
OrganizedScan organizedScan(std::mt19937& rng, const Eigen::Vector3d& o, int rows, int cols, bool bad_origins,
                            const Eigen::Isometry3d* T = nullptr) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  OrganizedScan out;
  Scan& s = out.world;
  s.cloud.rows = rows;
  s.cloud.cols = cols;
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const double az = -0.8 + 1.6 * c / cols, el = -0.3 + 0.6 * r / rows;
      const Eigen::Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      // smooth ranges with steps; some long enough to leave the box
      double range = 0.9 + 0.5 * std::sin(3.0 * az) + 0.3 * std::cos(5.0 * el) + (c % 23 < 4 ? 1.6 : 0.0);
      const double pick = u(rng);
      if (pick < 0.02) range = 0.01 + 0.02 * u(rng);  // a single-voxel beam (mostly)
      const Eigen::Vector3d jitter = 0.002 * Eigen::Vector3d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
      Eigen::Vector3d origin = o + jitter, p = origin + range * d;
      if (r >= 5 && r <= 7 && c >= 10 && c <= 20) p = Eigen::Vector3d::Constant(nan);  // a hole
      else if (pick > 0.98) p.x() = nan;
      else if (pick > 0.975) p.y() = (pick > 0.9775 ? inf : -inf);
      if (bad_origins && u(rng) < 0.03) origin.z() = (u(rng) < 0.5 ? nan : inf);
      CloudPoint cp{static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()), 0.0f};
      const std::size_t i = s.cloud.points.size();
      if (c > 0 && pick > 0.9 && pick < 0.94) cp = s.cloud.points[i - 1];  // a duplicate
      else if (r > 0 && pick > 0.94 && pick < 0.96) cp = s.cloud.points[i - static_cast<std::size_t>(cols)];  // of the row up
      s.cloud.points.push_back(cp);
      s.origins.push_back(origin);
    }
  if (T) {
    const Eigen::Isometry3d inv = T->inverse();
    const Eigen::Matrix3d R = T->linear();
    const Eigen::Vector3d t = T->translation();
    out.sensor_cloud = s.cloud;
    out.sensor_origins = s.origins;
    for (std::size_t i = 0; i < s.origins.size(); ++i) {
      CloudPoint& cp = out.sensor_cloud.points[i];
      if (isFinite(cp)) {
        const Eigen::Vector3d q = inv * Eigen::Vector3d(cp.x, cp.y, cp.z);
        cp.x = static_cast<float>(q.x()), cp.y = static_cast<float>(q.y()), cp.z = static_cast<float>(q.z());
        const Eigen::Vector3d w = R * Eigen::Vector3d(cp.x, cp.y, cp.z) + t;
        s.points.push_back(w);
      } else {
        s.points.emplace_back(cp.x, cp.y, cp.z);
      }
      if (s.origins[i].allFinite()) {
        out.sensor_origins[i] = inv * s.origins[i];
        s.origins[i] = R * out.sensor_origins[i] + t;
      }
    }
  } else {
    for (const CloudPoint& cp : s.cloud.points) s.points.emplace_back(cp.x, cp.y, cp.z);
  }
  return out;
}

/// The grid of the organized-scan tests: 23 x 17 x 11 voxels, binary fractions (exact grid units).
VoxelGridConfig organizedScanGrid() {
  VoxelGridConfig c;
  c.origin_m = Eigen::Vector3d(-1.0, -0.5, -0.25);
  c.size_m = Eigen::Vector3d(2.875, 2.125, 1.375);
  c.resolution_m = 0.125;
  return c;
}

/// Options of the organized-scan tests.
ScanInsertOptions organizedScanOptions(const Variant& var, InsertMode mode, double max_range) {
  ScanInsertOptions opt;
  opt.threads = var.threads;
  opt.kernel = var.kernel;
  opt.mode = mode;
  opt.max_range_m = max_range;
  return opt;
}

/// Inserts an organized scan through overload 0 (one origin o), 1 (one origin per beam) or 2
/// (the sensor frame and T).
ScanInsertResult insertOrganized(VoxelGrid& g, int overload, const OrganizedScan& os, const Eigen::Vector3d& o,
                                 const Eigen::Isometry3d& T, const ScanInsertOptions& opt) {
  if (overload == 0) return g.insertScan(os.world.cloud, o, opt);
  if (overload == 1) return g.insertScan(os.world.cloud, os.world.origins, opt);
  return g.insertScan(os.sensor_cloud, os.sensor_origins, T, opt);
}

Eigen::Isometry3d organizedScanPose(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = t;
  return T;
}

}  // namespace

TEST_P(InsertReference, DiscretizedOrganizedScansMatchTheReference) {
  // The grouping pass of Discretized mode on organized clouds, through all three insertScan
  // overloads: it lists only beams whose voxel differs from the previous beam's and from the
  // beam's one row up, so the cases where that shortcut must not apply are all here (see
  // organizedScan). Several scans into one grid, more than it takes to clamp the log-odds at
  // both ends, so that pass 3's update is checked at the clamps too.
  const Variant var = GetParam();
  const VoxelGridConfig c = organizedScanGrid();
  const Eigen::Isometry3d T = organizedScanPose(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()) *
                                                    Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()),
                                                Eigen::Vector3d(0.3, -0.2, 0.4));
  for (int overload = 0; overload < 3; ++overload) {
    VoxelGrid g(c);
    ReferenceGrid ref(c, g.dims());
    std::mt19937 rng(314 + overload);
    for (int scan = 0; scan < 7; ++scan) {
      SCOPED_TRACE("overload " + std::to_string(overload) + ", scan " + std::to_string(scan));
      // Origin coordinates with unrelated fractions of a voxel: rays from one origin to voxel
      // centres then pass no voxel edge exactly (an origin like (0.3, 0.55, 0.4) makes some of
      // them do so, where the result depends on rounding; see VoxelGrid.hpp)
      const Eigen::Vector3d o(0.2 + 0.1 * std::sqrt(2.0) + 0.05 * (scan % 3), 0.5 + 0.03 * std::sqrt(3.0) - 0.04 * scan,
                              0.35 + 0.02 * std::sqrt(5.0));
      // odd row lengths: lane groups straddle rows; a ragged last group; in the last scans rows
      // shorter than a lane group (a row up within the same group of 8 beams) and of exactly 8
      const int rows = scan == 6 ? 301 : scan == 5 ? 240 : scan % 2 ? 37 : 41;
      const int cols = scan == 6 ? 7 : scan == 5 ? 8 : scan % 2 ? 53 : 47;
      OrganizedScan os = organizedScan(rng, o, rows, cols, overload > 0, overload == 2 ? &T : nullptr);
      Scan& s = os.world;
      if (overload == 0) std::fill(s.origins.begin(), s.origins.end(), o);  // one origin for all beams
      const ScanInsertOptions opt = organizedScanOptions(
          var, InsertMode::Discretized, scan == 3 ? 1.2 : std::numeric_limits<double>::infinity());
      const ScanInsertResult r = insertOrganized(g, overload, os, o, T, opt);
      std::size_t invalid = 0;
      const Scan rays = discretizedRays(s, c, g.dims(), invalid);
      ref.insert(rays.points, rays.origins, opt.max_range_m);
      EXPECT_EQ(r.beams, s.points.size());
      EXPECT_EQ(r.skipped_invalid, invalid);
      EXPECT_EQ(r.rays, rays.points.size());
      if (cols > 40) {
        EXPECT_LT(2 * r.rays, s.points.size());  // neighbouring beams share voxels (beams ending outside are rays each)
      }
      expectSameRayCounts(r, ref.last);
      expectSameGrid(g, ref);
      EXPECT_GT(invalid, 40u);  // holes, infinite points (and bad origins)
      EXPECT_GT(ref.last.outside_box + (rays.points.size() - ref.last.hits), 20u);  // beams ending outside
    }
    const auto [clamped_hi, clamped_lo] = ref.clampedCounts();
    EXPECT_GT(clamped_hi, 10u);
    EXPECT_GT(clamped_lo, 100u);
  }
}

TEST_P(InsertReference, ExactOrganizedScansMatchTheReference) {
  // Exact mode on organized scans, through all three insertScan overloads. With one thread and
  // a lane kernel the tiles of neighbouring beams skip the beams whose voxels are all marked
  // already and walk only pieces of some others (see VoxelGrid.hpp); the map must still be the
  // one of walking every beam, voxel for voxel, and the visit counts those of the per-beam
  // walks. The scans are dense (most beams covered), with holes, infinite points, beams leaving
  // the box, duplicates, single-voxel beams and bad origins (organizedScan), sizes that leave
  // ragged tiles and groups of 4, one scan cut by max_range, and several scans into one grid.
  const Variant var = GetParam();
  const VoxelGridConfig c = organizedScanGrid();
  const Eigen::Isometry3d T = organizedScanPose(Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitZ()) *
                                                    Eigen::AngleAxisd(0.15, Eigen::Vector3d::UnitX()),
                                                Eigen::Vector3d(0.25, -0.15, 0.3));
  const bool tiles = var.threads == 1 && var.kernel != VoxelWalkKernel::Scalar;
  for (int overload = 0; overload < 3; ++overload) {
    VoxelGrid g(c), walked(c);  // walked: the chunk pass (two threads) walks every beam
    ReferenceGrid ref(c, g.dims());
    std::mt19937 rng(2718 + overload);
    for (int scan = 0; scan < 5; ++scan) {
      SCOPED_TRACE("overload " + std::to_string(overload) + ", scan " + std::to_string(scan));
      const Eigen::Vector3d o(0.2 + 0.1 * std::sqrt(2.0) + 0.04 * scan, 0.5 + 0.03 * std::sqrt(3.0) - 0.05 * scan,
                              0.35 + 0.02 * std::sqrt(5.0));
      const int rows = scan == 4 ? 5 : 150 + 7 * scan, cols = scan == 4 ? 301 : 203 - 9 * scan;
      OrganizedScan os = organizedScan(rng, o, rows, cols, overload > 0, overload == 2 ? &T : nullptr);
      Scan& s = os.world;
      if (overload == 0) std::fill(s.origins.begin(), s.origins.end(), o);
      const ScanInsertOptions opt =
          organizedScanOptions(var, InsertMode::Exact, scan == 2 ? 1.1 : std::numeric_limits<double>::infinity());
      const ScanInsertResult r = insertOrganized(g, overload, os, o, T, opt);
      ScanInsertOptions two = opt;
      two.threads = 2;
      const ScanInsertResult rw = insertOrganized(walked, overload, os, o, T, two);
      expectSameCounts(r, rw);  // the tiles' lanes read the beams as the chunk pass does
      ref.insert(s.points, s.origins, opt.max_range_m);
      expectSameCounts(r, ref.last);
      EXPECT_EQ(r.rays, s.points.size() - r.skipped_invalid);
      expectSameGrid(g, ref);
      EXPECT_EQ(logOddsDiffer(g, walked), 0u);
      if (tiles && scan < 4) {
        EXPECT_GT(r.covered, r.rays / 2);  // the tiles did skip beams
      } else if (!tiles) {
        EXPECT_EQ(r.covered, 0u);
      }
      if (scan == 2) {
        EXPECT_GT(r.truncated, 1000u);
      }
    }
    const auto [clamped_hi, clamped_lo] = ref.clampedCounts();
    EXPECT_GT(clamped_hi, 5u);  // hit in every scan
    EXPECT_GT(clamped_lo, 100u);
  }
}

TEST_P(InsertReference, ExactTilesOnAVoxelLatticeMatchTheBeamWalks) {
  // A scan from a voxel corner through a lattice of directions whose beams run along voxel
  // faces and through edges and corners (the rounding cases of VoxelGrid.hpp). The tiles (one
  // thread) walk pieces of beams where the chunk pass (two threads) walks whole beams; both
  // must give the same map here.
  const Variant var = GetParam();
  if (var.threads != 1) GTEST_SKIP() << "compares one thread (tiles) with two (beam walks)";
  VoxelGridConfig c;
  c.origin_m = Eigen::Vector3d(-2.0, -2.0, -1.0);
  c.size_m = Eigen::Vector3d(4.0, 4.0, 2.0);
  c.resolution_m = 0.125;
  OrganizedCloud cloud;
  cloud.rows = 96;
  cloud.cols = 96;
  const Eigen::Vector3d o(0.0, 0.0, 0.0);  // a voxel corner
  for (int r = 0; r < cloud.rows; ++r)
    for (int q = 0; q < cloud.cols; ++q) {
      // directions of binary fractions onto a wall on a voxel face (upper rows: half a voxel
      // further): the points lie on faces and edges, some beams pass edges and corners exactly
      const Eigen::Vector3d d(8.0, (q - cloud.cols / 2) / 16.0, (r - cloud.rows / 2) / 16.0);
      const double wall = r < cloud.rows / 2 ? 1.5 : 1.5625;
      const Eigen::Vector3d p = o + d * (wall / 8.0);
      cloud.points.push_back(CloudPoint{static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()), 0.0f});
    }
  VoxelGrid a(c), b(c);
  ScanInsertOptions one, two;
  one.kernel = two.kernel = var.kernel;
  one.threads = 1, two.threads = 2;
  for (int scan = 0; scan < 2; ++scan) {
    const ScanInsertResult ra = a.insertScan(cloud, o, one), rb = b.insertScan(cloud, o, two);
    expectSameOutcome(ra, rb);
    if (var.kernel != VoxelWalkKernel::Scalar) {
      EXPECT_GT(ra.covered, cloud.size() / 4);
    }
  }
  EXPECT_EQ(logOddsDiffer(a, b), 0u);
}

TEST(ExactTiles, MatchTheChunkPassOnHostileScans) {
  // Seeded organized scans of what a hostile file could hold: huge and tiny coordinates, NaN
  // and infinite ones, points on voxel faces and corners, origins outside the box and on its
  // faces, zero-length beams, scans down to 4 x 4. The tiles (one thread) must give the map and
  // the counts of the chunk pass (two threads), which walks every beam.
  if (!voxelWalkKernelSupported(VoxelWalkKernel::Avx2)) GTEST_SKIP() << "no AVX2 walk on this CPU";
  std::mt19937 rng(4242);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  std::size_t covered = 0;
  for (int round = 0; round < 40; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    VoxelGridConfig c;
    c.resolution_m = round % 3 == 0 ? 0.125 : 0.1;
    c.origin_m = Eigen::Vector3d(-1.0, -1.0, -0.5);
    c.size_m = Eigen::Vector3d(2.0 + u(rng), 2.0, 1.0 + u(rng));
    OrganizedCloud cloud;
    cloud.rows = 4 + static_cast<int>(u(rng) * 60);
    cloud.cols = 4 + static_cast<int>(u(rng) * 60);
    const Eigen::Vector3d o = round % 5 == 0   ? Eigen::Vector3d(0.0, 0.0, 0.0)  // a voxel corner
                              : round % 5 == 1 ? Eigen::Vector3d(-1.0, 0.3, 0.1)  // on the box's face
                              : round % 5 == 2 ? Eigen::Vector3d(-3.0, 0.2, 0.1)  // outside the box
                                               : Eigen::Vector3d(0.1 * u(rng), 0.1 * u(rng), 0.05 * u(rng));
    for (int r = 0; r < cloud.rows; ++r)
      for (int q = 0; q < cloud.cols; ++q) {
        const double az = -0.9 + 1.8 * q / cloud.cols, el = -0.4 + 0.8 * r / cloud.rows;
        Eigen::Vector3d p = o + (0.3 + 1.5 * u(rng) * (u(rng) < 0.2 ? 3.0 : 1.0)) *
                                    Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
        const double pick = u(rng);
        if (pick < 0.03) p = Eigen::Vector3d(1e20, -1e20, 1e20);
        else if (pick < 0.05) p = Eigen::Vector3d(1e-300, 1e-300, 1e-300);
        else if (pick < 0.07) p.x() = nan;
        else if (pick < 0.08) p.z() = -inf;
        else if (pick < 0.10) p = o;  // a beam of length 0
        else if (pick < 0.14) p = (p / c.resolution_m).array().round().matrix() * c.resolution_m;  // on a corner
        else if (pick < 0.16) p.y() = std::floor(p.y() / c.resolution_m) * c.resolution_m;  // on a face
        cloud.points.push_back(CloudPoint{static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()), 0.0f});
      }
    VoxelGrid a(c), b(c);
    ScanInsertOptions one, two;
    one.kernel = two.kernel = VoxelWalkKernel::Avx2;
    two.threads = 2;
    if (round % 4 == 3) one.max_range_m = two.max_range_m = 1.0;
    for (int scan = 0; scan < 2; ++scan) {
      const ScanInsertResult ra = a.insertScan(cloud, o, one), rb = b.insertScan(cloud, o, two);
      expectSameOutcome(ra, rb);
      covered += ra.covered;
    }
    EXPECT_EQ(logOddsDiffer(a, b), 0u);
  }
  EXPECT_GT(covered, 10000u) << covered;  // the tiles did skip beams
}

TEST_P(InsertReference, RepeatedScansClampLikeTheReference) {
  // Exact mode, the same random scan 8 times: log-odds reach both clamps (pass 3's update at
  // the clamps, in lanes and one by one).
  const Variant var = GetParam();
  VoxelGridConfig c;
  c.origin_m = Eigen::Vector3d(-1.0, -0.5, -0.25);
  c.size_m = Eigen::Vector3d(2.875, 2.125, 1.375);
  c.resolution_m = 0.125;
  VoxelGrid g(c);
  ReferenceGrid ref(c, g.dims());
  std::mt19937 rng(4242);
  const Scan s = randomScan(rng, c, 3001);
  ScanInsertOptions o;
  o.threads = var.threads;
  o.kernel = var.kernel;
  for (int scan = 0; scan < 8; ++scan) {
    const ScanInsertResult r = g.insertScan(s.cloud, s.origins, o);
    ref.insert(s.points, s.origins, o.max_range_m);
    SCOPED_TRACE("scan " + std::to_string(scan));
    expectSameCounts(r, ref.last);
    expectSameGrid(g, ref);
  }
  const auto [hi, lo] = ref.clampedCounts();
  EXPECT_GT(hi, 100u);
  EXPECT_GT(lo, 500u);
}

TEST_P(InsertReference, DiscretizedPointsOnVoxelFacesMatchTheReference) {
  // Points on voxel faces and a few float steps beside them, on every axis, in an organized
  // scan from one origin. With a binary resolution the grid's double coordinates are exact, so
  // the voxel of such a point is decided by its last bits; a float computation of the
  // coordinate (rounding x - origin to 24 bits) puts many of them in the neighbouring voxel.
  // The grouping pass may take a float shortcut only where it cannot change the voxel.
  const Variant var = GetParam();
  VoxelGridConfig c;
  c.origin_m = Eigen::Vector3d(-1.0, -0.5, -0.25);
  c.size_m = Eigen::Vector3d(2.875, 2.125, 1.375);  // 23 x 17 x 11 voxels
  c.resolution_m = 0.125;
  VoxelGrid g(c);
  ReferenceGrid ref(c, g.dims());
  std::mt19937 rng(2718);
  std::uniform_int_distribution<int> ulps(-3, 3), kind(0, 3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  // unrelated fractions of a voxel: no ray to a voxel centre passes a voxel edge exactly
  const Eigen::Vector3d o =
      c.origin_m + Eigen::Vector3d(11.0 + std::sqrt(0.1), 8.0 + std::sqrt(0.3), 5.0 + std::sqrt(0.7)) * c.resolution_m;
  for (int scan = 0; scan < 3; ++scan) {
    Scan s;
    s.cloud.rows = 24;
    s.cloud.cols = 64;
    std::size_t on_face = 0;
    for (int i = 0; i < s.cloud.rows * s.cloud.cols; ++i) {
      float q[3];
      for (int a = 0; a < 3; ++a) {
        const int n = g.dims()[a];
        if (kind(rng) == 0) {  // anywhere in the box
          q[a] = static_cast<float>(c.origin_m[a] + c.size_m[a] * u(rng));
          continue;
        }
        // a face and 0 to 3 float steps to either side; in the last scan also the box's own
        // faces (points just inside and just outside the box)
        const int k = std::uniform_int_distribution<int>(scan < 2 ? 1 : 0, scan < 2 ? n - 1 : n)(rng);
        float x = static_cast<float>(c.origin_m[a] + k * c.resolution_m);
        const int steps = ulps(rng);
        for (int t = 0; t < std::abs(steps); ++t)
          x = std::nextafter(x, steps > 0 ? std::numeric_limits<float>::infinity() : -std::numeric_limits<float>::infinity());
        q[a] = x;
        ++on_face;
      }
      const CloudPoint cp{q[0], q[1], q[2], 0.0f};
      s.cloud.points.push_back(cp);
      s.points.emplace_back(cp.x, cp.y, cp.z);
      s.origins.push_back(o);
    }
    ScanInsertOptions opt;
    opt.threads = var.threads;
    opt.kernel = var.kernel;
    opt.mode = InsertMode::Discretized;
    const ScanInsertResult r = g.insertScan(s.cloud, o, opt);
    std::size_t invalid = 0;
    const Scan rays = discretizedRays(s, c, g.dims(), invalid);
    ref.insert(rays.points, rays.origins, opt.max_range_m);
    SCOPED_TRACE("scan " + std::to_string(scan));
    EXPECT_EQ(r.rays, rays.points.size());
    EXPECT_EQ(r.outside_box, ref.last.outside_box);
    EXPECT_EQ(r.hits, ref.last.hits);
    EXPECT_EQ(r.voxels_hit, ref.last.voxels_hit);
    EXPECT_GT(on_face, 3000u);
    if (scan == 2) {
      // Beams ending exactly on a face of the box itself end where the walk's result depends on
      // rounding (VoxelGrid.hpp), whatever the grouping; the grouping decides the rays and hits
      // checked above.
      EXPECT_GT(r.rays, r.hits + 20);  // points just outside
      continue;
    }
    EXPECT_EQ(r.voxels_traversed, ref.last.voxels_traversed);
    EXPECT_EQ(r.voxels_missed, ref.last.voxels_missed);
    expectSameGrid(g, ref);
  }
}

TEST_P(InsertReference, DiscretizedGroupingNearFacesAtADecimalResolution) {
  // The grid's voxel of a point is floor((p - origin) * (1 / resolution)) in doubles. At a
  // decimal resolution neither 1 / resolution nor the origin is exact in float, so a float
  // computation of that coordinate lands on either side of a face for points within a few
  // float steps of it. Here most points are: the endpoint voxels (their count, from a std::set
  // of the keys computed in doubles, and the hit voxels) and the grid must come out as with
  // the scalar grouping, which computes every key in doubles.
  const Variant var = GetParam();
  VoxelGridConfig c;
  c.origin_m = Eigen::Vector3d(-3.5, -3.0, -0.5);
  c.size_m = Eigen::Vector3d(2.0, 1.5, 1.0);  // 20 x 15 x 10 voxels
  c.resolution_m = 0.1;
  VoxelGrid g(c), scalar(c);
  const double inv = 1.0 / c.resolution_m;
  std::mt19937 rng(1618);
  std::uniform_int_distribution<int> ulps(-4, 4), kind(0, 4);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Eigen::Vector3d o = c.origin_m + Eigen::Vector3d(0.9 + 0.01 * std::sqrt(2.0), 0.7 + 0.01 * std::sqrt(3.0), 0.5);
  for (int scan = 0; scan < 3; ++scan) {
    OrganizedCloud cloud;
    cloud.rows = 32;
    cloud.cols = 64;
    std::set<std::array<long, 3>> keys;
    std::size_t outside = 0;
    for (int i = 0; i < cloud.rows * cloud.cols; ++i) {
      float q[3];
      for (int a = 0; a < 3; ++a) {
        const int n = g.dims()[a];
        if (kind(rng) == 0) {
          q[a] = static_cast<float>(c.origin_m[a] + c.size_m[a] * u(rng));
          continue;
        }
        const int k = std::uniform_int_distribution<int>(0, n)(rng);
        float x = static_cast<float>(c.origin_m[a] + k * c.resolution_m);
        const int steps = ulps(rng);
        for (int t = 0; t < std::abs(steps); ++t)
          x = std::nextafter(x, steps > 0 ? std::numeric_limits<float>::infinity() : -std::numeric_limits<float>::infinity());
        q[a] = x;
      }
      cloud.points.push_back(CloudPoint{q[0], q[1], q[2], 0.0f});
      std::array<long, 3> key{};
      bool in = true;
      for (int a = 0; a < 3; ++a) {
        const double v = (static_cast<double>(q[a]) - c.origin_m[a]) * inv;
        in = in && v >= 0.0 && v < g.dims()[a];
        key[a] = static_cast<long>(std::floor(v));
      }
      if (in) keys.insert(key);
      else ++outside;
    }
    ScanInsertOptions opt;
    opt.threads = var.threads;
    opt.kernel = var.kernel;
    opt.mode = InsertMode::Discretized;
    const ScanInsertResult r = g.insertScan(cloud, o, opt);
    ScanInsertOptions sopt = opt;
    sopt.kernel = VoxelWalkKernel::Scalar;
    sopt.threads = 1;
    const ScanInsertResult rs = scalar.insertScan(cloud, o, sopt);
    SCOPED_TRACE("scan " + std::to_string(scan));
    EXPECT_EQ(r.rays, keys.size() + outside);
    EXPECT_EQ(r.hits, keys.size());
    EXPECT_EQ(r.voxels_hit, keys.size());
    EXPECT_GT(outside, 50u);
    EXPECT_EQ(r.voxels_traversed, rs.voxels_traversed);
    EXPECT_EQ(r.voxels_missed, rs.voxels_missed);
    std::size_t differ = 0;
    for (int k = 0; k < g.dims().z(); ++k)
      for (int j = 0; j < g.dims().y(); ++j)
        for (int i = 0; i < g.dims().x(); ++i) {
          const Eigen::Vector3i v(i, j, k);
          differ += g.state(v) != scalar.state(v) || g.logOdds(v) != scalar.logOdds(v);
        }
    EXPECT_EQ(differ, 0u);
  }
}

INSTANTIATE_TEST_SUITE_P(Walks, InsertReference,
                         ::testing::Values(Variant{VoxelWalkKernel::Auto, 1}, Variant{VoxelWalkKernel::Scalar, 1},
                                           Variant{VoxelWalkKernel::Avx2, 1}, Variant{VoxelWalkKernel::Avx512, 1},
                                           Variant{VoxelWalkKernel::Avx2, 2}, Variant{VoxelWalkKernel::Avx512, 2},
                                           Variant{VoxelWalkKernel::Scalar, 3}),
                         [](const ::testing::TestParamInfo<Variant>& i) {
                           return std::string(toString(i.param.kernel)) + "Threads" + std::to_string(i.param.threads);
                         });
