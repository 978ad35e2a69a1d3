#pragma once
/// \file VoxelGrid.hpp
/// A bounded 3-D occupancy grid (unknown / empty / occupied) in the world frame, filled from
/// calibrated scans by carving every beam from its origin to its hit with an exact 3-D voxel
/// traversal (Amanatides & Woo 1987). Flat arrays, no per-voxel allocation, plain C++ and Eigen.
///
/// Geometry. Voxel (i, j, k) covers the half-open box
///   [origin.x + i*res, origin.x + (i+1)*res) x [.. j ..) x [.. k ..)
/// so every point of the world box belongs to exactly one voxel (floor convention). Choose the
/// origin as a multiple of the resolution to share the grid of OctoMap (whose voxel keys are
/// floor(coordinate / res)).
///
/// Fusion rule (the one OctoMap's insertPointCloud applies, so both maps can be compared):
/// - within one scan every voxel receives at most one update: "hit" if at least one beam of the
///   scan ends in it (occupied wins inside a scan), otherwise "miss" if at least one beam of the
///   scan passes through it; the voxel holding a beam's origin is carved too, unless the beam
///   ends there;
/// - across scans the updates add up as log-odds, clamped to [clamp_min, clamp_max] after
///   every update;
/// - a voxel is Unknown until its first update, then Occupied if its log-odds is
///   >= occupied_threshold, Empty otherwise.
/// Exactness: the walk visits every voxel that holds a point of the segment and no other, up to
/// double rounding for segments passing within ~1e-12 voxel of an edge or corner. Its cost is one
/// step per voxel per beam. insertScan walks the beams of a chunk side by side (16 at a time in
/// AVX-512 lanes, or 8 in AVX2 lanes, chosen at run time like the conversion kernels; the same
/// double arithmetic as traverseGridSegment, so the same voxels) and, with
/// ScanInsertOptions::threads != 1, chunks in parallel (oneTBB).
/// Tiles (Exact mode, an organized cloud, one thread, a lane kernel): within a scan a voxel is
/// passed by many beams, and the map depends only on which voxels are passed. So insertScan
/// walks a grid of seed beams first and then, for 32 x 32 tiles of neighbouring beams and their
/// quarters down to single beams, proves from bounds on the beams' starts and directions that
/// every voxel a group's beams could pass is marked already; those beams are not walked
/// (ScanInsertResult::covered), every other beam is walked whole as above. The map is the one of
/// walking every beam, voxel for voxel (docs/mapping.md, "How exact insertion is computed").
/// ScanInsertOptions::mode = Discretized walks one ray per distinct endpoint voxel instead of
/// every beam (OctoMap's discretize): far fewer rays, a coarser carving of free space. Within a scan every walk only raises a per-voxel scan mark (1 = passed,
/// 2 = hit); one pass over the box the scan touched then applies the updates, so the result does
/// not depend on the beam order or on the thread count.
/// Beams whose point or origin is not finite (NaN: no return) are skipped. Beams longer than
/// max_range_m are carved up to max_range_m (the voxel holding that truncated end included) and
/// produce no hit. Beams are clipped to the world box: the part inside is carved, and a hit
/// outside the box is dropped.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/Cloud.hpp"

namespace rangenav {

enum class VoxelState : std::uint8_t { Unknown = 0, Empty = 1, Occupied = 2 };

/// Parameters of a VoxelGrid. The update defaults are OctoMap's (log-odds of p = 0.7 / 0.4,
/// clamping at p = 0.12 / 0.97, threshold p = 0.5).
struct VoxelGridConfig {
  Eigen::Vector3d origin_m = Eigen::Vector3d::Zero();      ///< [m] min corner of voxel (0,0,0), world frame
  Eigen::Vector3d size_m = Eigen::Vector3d(10.0, 10.0, 3.0);  ///< [m] extent of the world box; voxels per axis = ceil(size/res)
  double resolution_m = 0.05;                               ///< [m] voxel edge
  float hit_log_odds = 0.85f;                               ///< [log-odds] added to a voxel a beam of the scan ends in (> 0)
  float miss_log_odds = -0.4f;                              ///< [log-odds] added to a voxel beams only pass through (< 0)
  float clamp_min_log_odds = -2.0f;                         ///< [log-odds] lower clamp (< 0)
  float clamp_max_log_odds = 3.5f;                          ///< [log-odds] upper clamp (> 0)
  float occupied_threshold_log_odds = 0.0f;                 ///< [log-odds] occupied if log-odds >= this
  std::size_t max_voxels = 300'000'000;                     ///< refuse grids larger than this (9 bytes per voxel)
};

/// Throws ConfigError naming `where` and the offending key when a value is out of range.
void validate(const VoxelGridConfig& cfg, const char* where = "VoxelGridConfig");

/// Which beams an insertion walks.
enum class InsertMode : std::uint8_t {
  /// Every beam is walked from its origin to its point: the voxels OctoMap's full
  /// insertPointCloud marks (discretize = false).
  Exact = 0,
  /// One ray per distinct endpoint voxel: the beams of a scan are grouped by the voxel (on the
  /// unbounded lattice of the grid) their point lies in, and one ray is walked per group, from
  /// the origin of the group's first beam (lowest index) to the centre of that voxel. OctoMap's
  /// insertPointCloud with discretize = true. max_range_m applies to that ray.
  Discretized = 1,
};

/// The voxel walk kernels. Auto picks, at run time, AVX-512 where the CPU has it, else AVX2,
/// else the scalar walk; all give the same voxels (the same double arithmetic).
enum class VoxelWalkKernel : std::uint8_t { Auto = 0, Scalar = 1, Avx2 = 2, Avx512 = 3 };

/// "auto", "scalar", "avx2", "avx512".
const char* toString(VoxelWalkKernel k);
/// Whether this CPU and build can run the kernel (Auto and Scalar: always).
bool voxelWalkKernelSupported(VoxelWalkKernel k);
/// The kernel Auto resolves to on this CPU (for a grid of moderate size; see insertScan).
VoxelWalkKernel voxelWalkKernelAuto();

/// Options of one scan insertion.
struct ScanInsertOptions {
  double max_range_m = std::numeric_limits<double>::infinity();  ///< [m] beams longer than this are carved up to it, no hit
  std::size_t threads = 1;  ///< threads of the insertion (oneTBB): 1 = the calling thread only, 0 = oneTBB's default; same result for any count
  InsertMode mode = InsertMode::Exact;                ///< every beam, or one ray per distinct endpoint voxel
  VoxelWalkKernel kernel = VoxelWalkKernel::Auto;     ///< a kernel other than Auto that the CPU lacks: ConfigError
};

/// What one insertion did.
struct ScanInsertResult {
  std::size_t beams = 0;             ///< points offered
  std::size_t skipped_invalid = 0;   ///< point or origin not finite (no return)
  std::size_t truncated = 0;         ///< longer than max_range_m: carved up to it, no hit
  std::size_t outside_box = 0;       ///< beams that do not touch the world box at all
  std::size_t hits = 0;              ///< beams (Exact) or rays (Discretized) whose hit lies inside the box
  std::size_t voxels_traversed = 0;  ///< voxel visits of the traversals (with repeats across beams; see covered)
  std::size_t covered = 0;           ///< Exact mode, tiles: beams not walked, each voxel they pass being marked already (counted in voxels_traversed as 1 + the faces they cross)
  std::size_t voxels_hit = 0;        ///< distinct voxels updated as hit
  std::size_t voxels_missed = 0;     ///< distinct voxels updated as miss
  std::size_t rays = 0;              ///< rays walked: beams touching the box (Exact) or distinct endpoint voxels (Discretized)
  VoxelWalkKernel kernel = VoxelWalkKernel::Scalar;  ///< the walk that ran
};

/// Voxel counts per state.
struct VoxelStateCounts {
  std::size_t unknown = 0;
  std::size_t empty = 0;
  std::size_t occupied = 0;
};

/// Exact voxel traversal of the segment q0 -> q1 given in grid units (voxel (i,j,k) is the unit
/// cube [i,i+1) x [j,j+1) x [k,k+1)), clipped to the box [0,dims). Calls
/// visit(i, j, k, linear_index) for every voxel that holds at least one point of the clipped
/// segment, in order along the segment, each once; linear_index = i + dims.x*(j + dims.y*k).
/// Where the segment crosses several voxel faces at once (an edge or corner), the half-open
/// convention decides: axes stepping up change voxel at the crossing, axes stepping down just
/// after it, so a corner crossing visits the voxel that owns the corner point too.
/// Returns false (and visits nothing) when the segment misses the box or is not finite;
/// `end_inside` tells whether q1 lies in the box (then the last voxel visited holds q1).
template <class Visit>
bool traverseGridSegment(const Eigen::Vector3d& q0, const Eigen::Vector3d& q1, const Eigen::Vector3i& dims,
                         Visit&& visit, bool* end_inside = nullptr);

class VoxelGrid {
public:
  /// Validates the configuration (ConfigError) and allocates the grid, all voxels Unknown.
  explicit VoxelGrid(const VoxelGridConfig& cfg);

  const VoxelGridConfig& config() const { return cfg_; }
  const Eigen::Vector3i& dims() const { return dims_; }            ///< voxels per axis
  double resolution() const { return cfg_.resolution_m; }          ///< [m]
  const Eigen::Vector3d& origin() const { return cfg_.origin_m; }  ///< [m]
  std::size_t voxelCount() const { return voxels_.size(); }
  std::uint32_t scansInserted() const { return scans_; }

  bool inside(const Eigen::Vector3i& v) const {
    return v.x() >= 0 && v.y() >= 0 && v.z() >= 0 && v.x() < dims_.x() && v.y() < dims_.y() && v.z() < dims_.z();
  }
  std::size_t index(const Eigen::Vector3i& v) const {
    return static_cast<std::size_t>(v.x()) +
           static_cast<std::size_t>(dims_.x()) * (static_cast<std::size_t>(v.y()) +
                                                  static_cast<std::size_t>(dims_.y()) * static_cast<std::size_t>(v.z()));
  }
  /// Voxel holding a world point [m] (may lie outside the grid; check inside()).
  Eigen::Vector3i voxelOf(const Eigen::Vector3d& p_world) const;
  /// World coordinates [m] of a voxel centre.
  Eigen::Vector3d voxelCentre(const Eigen::Vector3i& v) const {
    return cfg_.origin_m + cfg_.resolution_m * (v.cast<double>() + Eigen::Vector3d::Constant(0.5));
  }

  /// State of a voxel inside the grid (no bounds check beyond an assert-free index).
  VoxelState state(const Eigen::Vector3i& v) const { return stateOf(voxels_[index(v)]); }
  /// State of the voxel holding a world point; Unknown outside the grid.
  VoxelState stateAt(const Eigen::Vector3d& p_world) const;
  /// Log-odds of a voxel (0 while Unknown).
  float logOdds(const Eigen::Vector3i& v) const { return voxels_[index(v)].log_odds; }
  /// Sets a voxel by hand (map loading, tests): Occupied -> clamp_max, Empty -> clamp_min,
  /// Unknown -> never observed.
  void setState(const Eigen::Vector3i& v, VoxelState s);
  /// Sets a voxel's log-odds (clamped) and marks it observed.
  void setLogOdds(const Eigen::Vector3i& v, float log_odds);
  /// All voxels back to Unknown.
  void clear();

  VoxelStateCounts countStates() const;
  /// Centres [m] of all occupied voxels, world frame.
  std::vector<Eigen::Vector3d> occupiedCentres() const;

  /// Voxels the world segment a -> b passes through (clipped to the grid), in order.
  std::vector<Eigen::Vector3i> traverse(const Eigen::Vector3d& a_world, const Eigen::Vector3d& b_world) const;

  /// Inserts one scan whose points are in the world frame, all beams from one origin.
  ScanInsertResult insertScan(const OrganizedCloud& cloud_world, const Eigen::Vector3d& origin_world,
                              const ScanInsertOptions& opts = {});
  /// Inserts one scan with one origin per point (world frame), e.g. the exit point p_n of each
  /// pixel's beam. origins_world.size() must equal cloud_world.size() (InputError otherwise).
  ScanInsertResult insertScan(const OrganizedCloud& cloud_world, const std::vector<Eigen::Vector3d>& origins_world,
                              const ScanInsertOptions& opts = {});
  /// Same with points and per-pixel origins in the sensor frame (as ConversionTable and
  /// ScannerModel::ray(row, col).origin give them), mapped to the world by T_world_sensor on the fly.
  ScanInsertResult insertScan(const OrganizedCloud& cloud_sensor, const std::vector<Eigen::Vector3d>& origins_sensor,
                              const Eigen::Isometry3d& T_world_sensor, const ScanInsertOptions& opts = {});

private:
  struct Voxel {
    float log_odds;           ///< [log-odds]
    std::uint32_t last_scan;  ///< scan number of the last update, 0 = never observed
  };
  VoxelState stateOf(const Voxel& v) const {
    if (v.last_scan == 0) return VoxelState::Unknown;
    return v.log_odds >= cfg_.occupied_threshold_log_odds ? VoxelState::Occupied : VoxelState::Empty;
  }
  std::uint32_t beginScan();
  template <class PointAt, class OriginAt, class Group, class Source>
  ScanInsertResult insertImpl(std::size_t n, int rows, int cols, PointAt&& point_at, OriginAt&& origin_at,
                              Group&& group, const Source& source, const ScanInsertOptions& opts);

  VoxelGridConfig cfg_;
  Eigen::Vector3i dims_;
  double inv_res_ = 1.0;
  std::vector<Voxel> voxels_;
  std::vector<std::uint8_t> marks_;  ///< per-scan marks (0 none, 1 passed, 2 hit), all 0 between scans; one spare slot at the end, then 7 bytes of padding
  std::uint32_t scans_ = 0;  ///< scans inserted (stamps run from 1)
  std::vector<Eigen::Vector3d> ray_scratch_[2];  ///< Discretized: ray starts and ends [grid units], kept for the next scan
  std::vector<std::size_t> end_scratch_;         ///< Discretized: end voxel of each ray (max: outside the box)
  std::vector<std::int64_t> key_scratch_;        ///< Discretized: voxel keys of the beams the grouping looks up
  std::vector<std::size_t> slow_scratch_;        ///< Discretized: those beams (one slot per beam, kept for the next scan)
  std::vector<std::int32_t> row_scratch_;        ///< Discretized: voxel keys of the beams and the row before (organized clouds)
};

// ------------------------------------------------------------------------------------------------

namespace detail {

/// State of one exact voxel walk (Amanatides & Woo) in grid units. Crossing times are parameters
/// t in [0, 1] along q0 -> q1; an axis whose end voxel is reached gets t = infinity, so rounding
/// can never make the walk overshoot its end voxel.
struct GridWalk {
  double tx, ty, tz;        ///< next face crossing per axis
  double dtx, dty, dtz;     ///< t between faces per axis
  std::ptrdiff_t idx;       ///< linear index of the current voxel
  std::ptrdiff_t ix, iy, iz;  ///< index change of one step per axis (signed)
  int i, j, k;              ///< current voxel
  int sx, sy, sz;           ///< step direction per axis (-1, 0, 1)
  int nx, ny, nz;           ///< steps left per axis
  int remaining;            ///< steps left in all

  /// Clips q0 -> q1 to the box [0, dims) and places the walk on its first voxel. False when the
  /// segment misses the box or is not finite.
  bool init(const Eigen::Vector3d& q0, const Eigen::Vector3d& q1, const Eigen::Vector3i& dims, bool* end_inside) {
    if (end_inside) *end_inside = false;
    if (!q0.allFinite() || !q1.allFinite()) return false;
    const Eigen::Vector3d d = q1 - q0;
    double t0 = 0.0, t1 = 1.0;  // slab clipping of the parameter range
    for (int a = 0; a < 3; ++a) {
      const double n = dims[a];
      if (d[a] == 0.0) {
        if (q0[a] < 0.0 || q0[a] >= n) return false;
        continue;
      }
      double ta = (0.0 - q0[a]) / d[a];
      double tb = (n - q0[a]) / d[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    if (t0 > t1) return false;
    if (end_inside) {
      bool in = true;
      for (int a = 0; a < 3; ++a) in = in && q1[a] >= 0.0 && q1[a] < dims[a];
      *end_inside = in;
    }
    const double inf = std::numeric_limits<double>::infinity();
    int v[3], st[3], left[3];
    double tm[3], td[3];
    remaining = 0;
    for (int a = 0; a < 3; ++a) {
      // Start and end voxels, clamped into the grid against rounding at the box faces.
      const double qs = t0 == 0.0 ? q0[a] : q0[a] + t0 * d[a];
      const double qe = t1 == 1.0 ? q1[a] : q0[a] + t1 * d[a];
      v[a] = std::clamp(static_cast<int>(std::floor(qs)), 0, dims[a] - 1);
      const int e = std::clamp(static_cast<int>(std::floor(qe)), 0, dims[a] - 1);
      st[a] = d[a] > 0.0 ? 1 : (d[a] < 0.0 ? -1 : 0);
      left[a] = (e - v[a]) * st[a];
      if (st[a] == 0 || left[a] <= 0) {
        left[a] = 0;
        tm[a] = inf;
        td[a] = inf;
      } else {
        const double face = v[a] + (st[a] > 0 ? 1 : 0);  // next face crossed along this axis
        tm[a] = (face - q0[a]) / d[a];
        td[a] = 1.0 / std::abs(d[a]);
        remaining += left[a];
      }
    }
    const std::ptrdiff_t stride1 = dims[0], stride2 = static_cast<std::ptrdiff_t>(dims[0]) * dims[1];
    i = v[0], j = v[1], k = v[2];
    sx = st[0], sy = st[1], sz = st[2];
    nx = left[0], ny = left[1], nz = left[2];
    tx = tm[0], ty = tm[1], tz = tm[2];
    dtx = td[0], dty = td[1], dtz = td[2];
    ix = sx, iy = sy * stride1, iz = sz * stride2;
    idx = i + stride1 * j + stride2 * k;
    return true;
  }

  void stepX() {
    i += sx;
    idx += ix;
    tx = --nx == 0 ? std::numeric_limits<double>::infinity() : tx + dtx;
    --remaining;
  }
  void stepY() {
    j += sy;
    idx += iy;
    ty = --ny == 0 ? std::numeric_limits<double>::infinity() : ty + dty;
    --remaining;
  }
  void stepZ() {
    k += sz;
    idx += iz;
    tz = --nz == 0 ? std::numeric_limits<double>::infinity() : tz + dtz;
    --remaining;
  }

  /// Several faces at once (an edge or corner) at time t: up-stepping axes first (their new voxel
  /// owns the crossing point), then the down-stepping ones. Visits after each group that moved.
  template <class Visit>
  void tieStep(double t, Visit& visit) {
    const bool bx = tx == t, by = ty == t, bz = tz == t;
    const bool up = (bx && sx > 0) || (by && sy > 0) || (bz && sz > 0);
    const bool down = (bx && sx < 0) || (by && sy < 0) || (bz && sz < 0);
    if (bx && sx > 0) stepX();
    if (by && sy > 0) stepY();
    if (bz && sz > 0) stepZ();
    if (up && down) visit(i, j, k, static_cast<std::size_t>(idx));
    if (bx && sx < 0) stepX();
    if (by && sy < 0) stepY();
    if (bz && sz < 0) stepZ();
    visit(i, j, k, static_cast<std::size_t>(idx));
  }

  /// One step (the smallest crossing time wins), then visits. Requires remaining > 0.
  template <class Visit>
  void step(Visit& visit) {
    if (tx < ty) {
      if (tx < tz) stepX();
      else if (tz < tx) stepZ();
      else return tieStep(tx, visit);
    } else if (ty < tx) {
      if (ty < tz) stepY();
      else if (tz < ty) stepZ();
      else return tieStep(ty, visit);
    } else {
      if (tz < tx) stepZ();
      else return tieStep(tx, visit);
    }
    visit(i, j, k, static_cast<std::size_t>(idx));
  }
};

}  // namespace detail

template <class Visit>
bool traverseGridSegment(const Eigen::Vector3d& q0, const Eigen::Vector3d& q1, const Eigen::Vector3i& dims,
                         Visit&& visit, bool* end_inside) {
  detail::GridWalk w;
  if (!w.init(q0, q1, dims, end_inside)) return false;
  visit(w.i, w.j, w.k, static_cast<std::size_t>(w.idx));
  while (w.remaining > 0) w.step(visit);
  return true;
}

}  // namespace rangenav
