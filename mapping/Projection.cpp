#include "mapping/Projection.hpp"

#include <string>

#include "core/Error.hpp"

namespace rangenav {

void validate(const ProjectionConfig& c, const char* where) {
  const std::string w(where);
  if (!std::isfinite(c.z_min_m) || !std::isfinite(c.z_max_m))
    throw ConfigError(w + ": z_min_m and z_max_m must be finite [m]");
  if (!(c.z_max_m > c.z_min_m))
    throw ConfigError(w + ": z_max_m (" + std::to_string(c.z_max_m) + ") must be greater than z_min_m (" +
                      std::to_string(c.z_min_m) + ") [m]");
  if (!std::isfinite(c.floor_band_m) || c.floor_band_m < 0.0)
    throw ConfigError(w + ": floor_band_m must be finite and >= 0 [m], got " + std::to_string(c.floor_band_m));
  if (c.require_floor && !(c.floor_band_m > 0.0))
    throw ConfigError(w + ": floor_band_m must be > 0 [m] when require_floor is set");
}

ProjectionResult projectToGrid2D(const VoxelGrid& vg, const ProjectionConfig& cfg) {
  validate(cfg);
  const Eigen::Vector3i& n = vg.dims();
  const double res = vg.resolution();
  const double oz = vg.origin().z();
  const double top = oz + n.z() * res;

  // Layers overlapping [z_min, z_max): k with z_k < z_max and z_k + res > z_min.
  auto firstAbove = [&](double z) {  // smallest k with oz + (k+1)*res > z
    return static_cast<int>(std::floor((z - oz) / res));
  };
  auto endBelow = [&](double z) {  // one past the largest k with oz + k*res < z
    return static_cast<int>(std::ceil((z - oz) / res));
  };
  if (cfg.z_max_m <= oz || cfg.z_min_m >= top)
    throw ConfigError("projectToGrid2D: band [" + std::to_string(cfg.z_min_m) + ", " + std::to_string(cfg.z_max_m) +
                      ") m does not overlap the voxel grid's z range [" + std::to_string(oz) + ", " +
                      std::to_string(top) + ") m");
  ProjectionResult r;
  r.band_k_begin = std::clamp(firstAbove(cfg.z_min_m), 0, n.z());
  r.band_k_end = std::clamp(endBelow(cfg.z_max_m), 0, n.z());
  r.floor_k_end = r.band_k_begin;
  r.floor_k_begin = std::clamp(firstAbove(cfg.z_min_m - cfg.floor_band_m), 0, r.floor_k_end);
  if (cfg.require_floor && r.floor_k_begin == r.floor_k_end)
    throw ConfigError("projectToGrid2D: floor band [" + std::to_string(cfg.z_min_m - cfg.floor_band_m) + ", " +
                      std::to_string(cfg.z_min_m) + ") m lies below the voxel grid (z from " + std::to_string(oz) +
                      " m); lower the grid origin or set require_floor = false");

  r.grid = Grid2D(n.x(), n.y(), res, Cell::Unknown);
  r.grid.origin_m = vg.origin().head<2>();

  // Per column flags, accumulated layer by layer (x fastest, as the voxels are stored).
  enum : std::uint8_t { kBandOcc = 1, kBandEmpty = 2, kFloor = 4 };
  std::vector<std::uint8_t> flags(static_cast<std::size_t>(n.x()) * n.y(), 0);
  auto scan = [&](int k0, int k1, bool band) {
    for (int k = k0; k < k1; ++k)
      for (int j = 0; j < n.y(); ++j)
        for (int i = 0; i < n.x(); ++i) {
          const VoxelState s = vg.state(Eigen::Vector3i(i, j, k));
          std::uint8_t& f = flags[static_cast<std::size_t>(j) * n.x() + i];
          if (band) {
            if (s == VoxelState::Occupied) f |= kBandOcc;
            else if (s == VoxelState::Empty) f |= kBandEmpty;
          } else if (s == VoxelState::Occupied) {
            f |= kFloor;
          }
        }
  };
  scan(r.floor_k_begin, r.floor_k_end, false);
  scan(r.band_k_begin, r.band_k_end, true);

  for (int j = 0; j < n.y(); ++j)
    for (int i = 0; i < n.x(); ++i) {
      const std::uint8_t f = flags[static_cast<std::size_t>(j) * n.x() + i];
      Cell c = Cell::Unknown;
      if (f & kBandOcc) c = Cell::Occupied;
      else if ((f & kBandEmpty) && (!cfg.require_floor || (f & kFloor))) c = Cell::Empty;
      r.grid.at(i, j) = c;
      if (c == Cell::Occupied) ++r.occupied;
      else if (c == Cell::Empty) ++r.empty;
      else ++r.unknown;
    }
  return r;
}

}  // namespace rangenav
