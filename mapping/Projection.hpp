#pragma once
/// \file Projection.hpp
/// Projection of a VoxelGrid (world z up) to a Grid2D for a robot that occupies the height band
/// [z_min, z_max]. The 2-D grid has the voxel grid's x/y cells (same origin, resolution, size).
///
/// Which voxels count. A voxel of column (i, j) belongs to the band when its vertical extent
/// [z_k, z_k + res) overlaps [z_min_m, z_max_m) (so a voxel straddling z_min or z_max counts as
/// band: obstacles are never missed). The floor band is the `floor_band_m` of voxels just below
/// the band: voxels whose extent overlaps [z_min_m - floor_band_m, z_min_m) and that are not band
/// voxels.
///
/// The rule, per column:
/// - Occupied: at least one Occupied voxel in the band (obstacle at robot height, however low);
/// - Empty:    no Occupied voxel in the band, at least one Empty voxel in the band, and (when
///             require_floor) the floor was seen: at least one Occupied voxel in the floor band.
///             An overhang above z_max does not matter;
/// - Unknown:  otherwise: band never observed, or the floor not seen there (beams that only pass
///             above the floor, e.g. grazing it far away, prove no floor; a hole, a stair down
///             or a cliff also stays Unknown rather than Empty).
/// Empty voxels in the floor band are not evidence of a floor (grazing beams carve them too).
#include "mapping/Grid2D.hpp"
#include "mapping/VoxelGrid.hpp"

namespace rangenav {

struct ProjectionConfig {
  double z_min_m = 0.05;        ///< [m] bottom of the robot's height band, world z
  double z_max_m = 1.50;        ///< [m] top of the robot's height band, world z
  double floor_band_m = 0.15;   ///< [m] thickness of the floor band just below z_min_m
  bool require_floor = true;    ///< Empty needs the floor seen (false: a clear band suffices)
};

/// Throws ConfigError (naming `where` and the key) on a bad band.
void validate(const ProjectionConfig& cfg, const char* where = "ProjectionConfig");

/// Counts per output state, and the voxel layers used.
struct ProjectionResult {
  Grid2D grid;                 ///< the 2-D map
  int band_k_begin = 0;        ///< first voxel layer of the band
  int band_k_end = 0;          ///< one past the last voxel layer of the band
  int floor_k_begin = 0;       ///< first voxel layer of the floor band
  int floor_k_end = 0;         ///< one past the last voxel layer of the floor band (== band_k_begin)
  std::size_t occupied = 0;    ///< cells
  std::size_t empty = 0;       ///< cells
  std::size_t unknown = 0;     ///< cells
};

/// Projects the grid. Throws ConfigError when the band does not overlap the grid's z range, or
/// when require_floor is set and the floor band lies entirely below the grid.
ProjectionResult projectToGrid2D(const VoxelGrid& voxels, const ProjectionConfig& cfg);

}  // namespace rangenav
