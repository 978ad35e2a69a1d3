#include "mapping/VoxelGrid.hpp"

#include <string>

#include "core/Error.hpp"

namespace rangenav {

namespace {

std::string key(const char* where, const char* name) { return std::string(where) + ": " + name; }

bool finite(const CloudPoint& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

}  // namespace

void validate(const VoxelGridConfig& c, const char* where) {
  if (!(c.resolution_m > 0.0) || !std::isfinite(c.resolution_m))
    throw ConfigError(key(where, "resolution_m") + " must be a finite value > 0 [m], got " +
                      std::to_string(c.resolution_m));
  if (!c.origin_m.allFinite()) throw ConfigError(key(where, "origin_m") + " must be finite [m]");
  for (int a = 0; a < 3; ++a)
    if (!(c.size_m[a] > 0.0) || !std::isfinite(c.size_m[a]))
      throw ConfigError(key(where, "size_m") + " must be finite and > 0 on every axis [m], got " +
                        std::to_string(c.size_m[a]) + " on axis " + std::to_string(a));
  if (!(c.hit_log_odds > 0.0f)) throw ConfigError(key(where, "hit_log_odds") + " must be > 0");
  if (!(c.miss_log_odds < 0.0f)) throw ConfigError(key(where, "miss_log_odds") + " must be < 0");
  if (!(c.clamp_min_log_odds < 0.0f)) throw ConfigError(key(where, "clamp_min_log_odds") + " must be < 0");
  if (!(c.clamp_max_log_odds > 0.0f)) throw ConfigError(key(where, "clamp_max_log_odds") + " must be > 0");
  if (!(c.occupied_threshold_log_odds >= c.clamp_min_log_odds && c.occupied_threshold_log_odds <= c.clamp_max_log_odds))
    throw ConfigError(key(where, "occupied_threshold_log_odds") + " must lie in [clamp_min_log_odds, clamp_max_log_odds]");
  double total = 1.0;
  for (int a = 0; a < 3; ++a) {
    const double n = std::ceil(c.size_m[a] / c.resolution_m - 1e-9);
    if (n > static_cast<double>(std::numeric_limits<int>::max() / 2))
      throw ConfigError(key(where, "size_m") + " / resolution_m gives too many voxels on axis " + std::to_string(a));
    total *= n;
  }
  if (total > static_cast<double>(c.max_voxels))
    throw ConfigError(key(where, "size_m") + " at this resolution_m needs " + std::to_string(total) +
                      " voxels, more than max_voxels = " + std::to_string(c.max_voxels));
}

VoxelGrid::VoxelGrid(const VoxelGridConfig& cfg) : cfg_(cfg) {
  validate(cfg_);
  for (int a = 0; a < 3; ++a)
    dims_[a] = std::max(1, static_cast<int>(std::ceil(cfg_.size_m[a] / cfg_.resolution_m - 1e-9)));
  inv_res_ = 1.0 / cfg_.resolution_m;
  voxels_.assign(static_cast<std::size_t>(dims_.x()) * dims_.y() * dims_.z(), Voxel{0.0f, 0});
}

Eigen::Vector3i VoxelGrid::voxelOf(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d q = (p - cfg_.origin_m) * inv_res_;
  return Eigen::Vector3i(static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())),
                         static_cast<int>(std::floor(q.z())));
}

VoxelState VoxelGrid::stateAt(const Eigen::Vector3d& p) const {
  if (!p.allFinite()) return VoxelState::Unknown;
  const Eigen::Vector3d q = (p - cfg_.origin_m) * inv_res_;
  for (int a = 0; a < 3; ++a)
    if (!(q[a] >= 0.0 && q[a] < dims_[a])) return VoxelState::Unknown;
  const Eigen::Vector3i v = voxelOf(p);
  return inside(v) ? state(v) : VoxelState::Unknown;
}

void VoxelGrid::setState(const Eigen::Vector3i& v, VoxelState s) {
  Voxel& x = voxels_[index(v)];
  switch (s) {
    case VoxelState::Unknown: x = Voxel{0.0f, 0}; break;
    case VoxelState::Empty: x = Voxel{cfg_.clamp_min_log_odds, std::max<std::uint32_t>(scans_, 1)}; break;
    case VoxelState::Occupied: x = Voxel{cfg_.clamp_max_log_odds, std::max<std::uint32_t>(scans_, 1)}; break;
  }
}

void VoxelGrid::setLogOdds(const Eigen::Vector3i& v, float l) {
  voxels_[index(v)] =
      Voxel{std::clamp(l, cfg_.clamp_min_log_odds, cfg_.clamp_max_log_odds), std::max<std::uint32_t>(scans_, 1)};
}

void VoxelGrid::clear() {
  std::fill(voxels_.begin(), voxels_.end(), Voxel{0.0f, 0});
  scans_ = 0;
}

VoxelStateCounts VoxelGrid::countStates() const {
  VoxelStateCounts c;
  for (const Voxel& v : voxels_) {
    switch (stateOf(v)) {
      case VoxelState::Unknown: ++c.unknown; break;
      case VoxelState::Empty: ++c.empty; break;
      case VoxelState::Occupied: ++c.occupied; break;
    }
  }
  return c;
}

std::vector<Eigen::Vector3d> VoxelGrid::occupiedCentres() const {
  std::vector<Eigen::Vector3d> out;
  std::size_t idx = 0;
  for (int k = 0; k < dims_.z(); ++k)
    for (int j = 0; j < dims_.y(); ++j)
      for (int i = 0; i < dims_.x(); ++i, ++idx)
        if (stateOf(voxels_[idx]) == VoxelState::Occupied) out.push_back(voxelCentre(Eigen::Vector3i(i, j, k)));
  return out;
}

std::vector<Eigen::Vector3i> VoxelGrid::traverse(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  std::vector<Eigen::Vector3i> out;
  traverseGridSegment((a - cfg_.origin_m) * inv_res_, (b - cfg_.origin_m) * inv_res_, dims_,
                      [&](int i, int j, int k, std::size_t) { out.emplace_back(i, j, k); });
  return out;
}

std::uint32_t VoxelGrid::beginScan() {
  if (scans_ == std::numeric_limits<std::uint32_t>::max()) {
    // Stamps only need to tell "this scan" from "earlier": renumber all observed voxels to 1.
    for (Voxel& v : voxels_)
      if (v.last_scan != 0) v.last_scan = 1;
    scans_ = 1;
  }
  return ++scans_;
}

template <class PointAt, class OriginAt>
ScanInsertResult VoxelGrid::insertImpl(std::size_t n, PointAt&& point_at, OriginAt&& origin_at,
                                       const ScanInsertOptions& opts) {
  if (!(opts.max_range_m > 0.0))
    throw ConfigError("ScanInsertOptions: max_range_m must be > 0 [m] (infinity for no limit)");
  ScanInsertResult r;
  r.beams = n;
  const std::uint32_t scan = beginScan();
  const float hit = cfg_.hit_log_odds, miss = cfg_.miss_log_odds;
  const float lo = cfg_.clamp_min_log_odds, hi = cfg_.clamp_max_log_odds;
  const double max_range = opts.max_range_m;
  const bool limited = std::isfinite(max_range);

  // Pass 1: hits. Marking them first lets "occupied wins within a scan" cost nothing in pass 2.
  for (std::size_t b = 0; b < n; ++b) {
    Eigen::Vector3d p, o;
    if (!point_at(b, p) || !origin_at(b, o)) continue;
    if (limited && (p - o).squaredNorm() > max_range * max_range) continue;
    const Eigen::Vector3d q = (p - cfg_.origin_m) * inv_res_;
    if (!(q.x() >= 0.0 && q.y() >= 0.0 && q.z() >= 0.0 && q.x() < dims_.x() && q.y() < dims_.y() && q.z() < dims_.z()))
      continue;
    const Eigen::Vector3i v(std::min(static_cast<int>(q.x()), dims_.x() - 1),
                            std::min(static_cast<int>(q.y()), dims_.y() - 1),
                            std::min(static_cast<int>(q.z()), dims_.z() - 1));
    ++r.hits;
    Voxel& x = voxels_[index(v)];
    if (x.last_scan != scan) {
      x.last_scan = scan;
      x.log_odds = std::min(x.log_odds + hit, hi);
      ++r.voxels_hit;
    }
  }

  // Pass 2: free space from each origin to its hit (the hit voxels are already stamped).
  Voxel* const vox = voxels_.data();
  std::size_t traversed = 0, missed = 0;
  for (std::size_t b = 0; b < n; ++b) {
    Eigen::Vector3d p, o;
    if (!point_at(b, p) || !origin_at(b, o)) {
      ++r.skipped_invalid;
      continue;
    }
    if (limited) {
      const double len = (p - o).norm();
      if (len > max_range) {
        p = o + (p - o) * (max_range / len);
        ++r.truncated;
      }
    }
    const bool touched = traverseGridSegment(
        (o - cfg_.origin_m) * inv_res_, (p - cfg_.origin_m) * inv_res_, dims_,
        [&](int, int, int, std::size_t idx) {
          ++traversed;
          Voxel& x = vox[idx];
          if (x.last_scan != scan) {
            x.last_scan = scan;
            x.log_odds = std::max(x.log_odds + miss, lo);
            ++missed;
          }
        });
    if (!touched) ++r.outside_box;
  }
  r.voxels_traversed = traversed;
  r.voxels_missed = missed;
  return r;
}

ScanInsertResult VoxelGrid::insertScan(const OrganizedCloud& cloud, const Eigen::Vector3d& origin,
                                       const ScanInsertOptions& opts) {
  const bool origin_ok = origin.allFinite();
  return insertImpl(
      cloud.size(),
      [&](std::size_t b, Eigen::Vector3d& p) {
        const CloudPoint& c = cloud.points[b];
        if (!finite(c)) return false;
        p = Eigen::Vector3d(c.x, c.y, c.z);
        return true;
      },
      [&](std::size_t, Eigen::Vector3d& o) {
        o = origin;
        return origin_ok;
      },
      opts);
}

ScanInsertResult VoxelGrid::insertScan(const OrganizedCloud& cloud, const std::vector<Eigen::Vector3d>& origins,
                                       const ScanInsertOptions& opts) {
  if (origins.size() != cloud.size())
    throw InputError("VoxelGrid::insertScan: " + std::to_string(origins.size()) + " beam origins for a cloud of " +
                     std::to_string(cloud.size()) + " points; expected one origin per point");
  return insertImpl(
      cloud.size(),
      [&](std::size_t b, Eigen::Vector3d& p) {
        const CloudPoint& c = cloud.points[b];
        if (!finite(c)) return false;
        p = Eigen::Vector3d(c.x, c.y, c.z);
        return true;
      },
      [&](std::size_t b, Eigen::Vector3d& o) {
        o = origins[b];
        return o.allFinite();
      },
      opts);
}

ScanInsertResult VoxelGrid::insertScan(const OrganizedCloud& cloud, const std::vector<Eigen::Vector3d>& origins,
                                       const Eigen::Isometry3d& T_world_sensor, const ScanInsertOptions& opts) {
  if (origins.size() != cloud.size())
    throw InputError("VoxelGrid::insertScan: " + std::to_string(origins.size()) + " beam origins for a cloud of " +
                     std::to_string(cloud.size()) + " points; expected one origin per point");
  if (!T_world_sensor.matrix().allFinite())
    throw InputError("VoxelGrid::insertScan: T_world_sensor is not finite");
  const Eigen::Matrix3d R = T_world_sensor.linear();
  const Eigen::Vector3d t = T_world_sensor.translation();
  return insertImpl(
      cloud.size(),
      [&](std::size_t b, Eigen::Vector3d& p) {
        const CloudPoint& c = cloud.points[b];
        if (!finite(c)) return false;
        p = R * Eigen::Vector3d(c.x, c.y, c.z) + t;
        return true;
      },
      [&](std::size_t b, Eigen::Vector3d& o) {
        if (!origins[b].allFinite()) return false;
        o = R * origins[b] + t;
        return true;
      },
      opts);
}

}  // namespace rangenav
