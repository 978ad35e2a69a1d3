// Projection of a voxel grid to a 2-D map for a robot height band.
#include <gtest/gtest.h>

#include "core/Error.hpp"
#include "mapping/Projection.hpp"
#include "tests/mapping/SyntheticRoom.hpp"

using namespace rangenav;

namespace {

// res 0.125 m, z from -0.25 m: layer k covers [-0.25 + k/8, -0.25 + (k+1)/8).
VoxelGridConfig handGrid() {
  VoxelGridConfig c;
  c.origin_m = Eigen::Vector3d(1.0, 2.0, -0.25);
  c.size_m = Eigen::Vector3d(1.0, 1.0, 2.25);
  c.resolution_m = 0.125;
  return c;
}

ProjectionConfig band() {
  ProjectionConfig p;
  p.z_min_m = 0.125;  // band layers 3..13: [0.125, 1.5)
  p.z_max_m = 1.5;
  p.floor_band_m = 0.25;  // floor layers 1..2: [-0.125, 0.125)
  return p;
}

void column(VoxelGrid& g, int i, int j, int k0, int k1, VoxelState s) {
  for (int k = k0; k < k1; ++k) g.setState(Eigen::Vector3i(i, j, k), s);
}

}  // namespace

TEST(Projection, BandLayersFollowTheDocumentedOverlapRule) {
  const VoxelGrid g(handGrid());
  ASSERT_EQ(g.dims(), Eigen::Vector3i(8, 8, 18));
  ProjectionResult r = projectToGrid2D(g, band());
  EXPECT_EQ(r.band_k_begin, 3);
  EXPECT_EQ(r.band_k_end, 14);
  EXPECT_EQ(r.floor_k_begin, 1);
  EXPECT_EQ(r.floor_k_end, 3);
  // A band edge inside a voxel: the straddling voxel belongs to the band.
  ProjectionConfig p = band();
  p.z_min_m = 0.2;   // inside layer 3 [0.125, 0.25)
  p.z_max_m = 1.4;   // inside layer 13 [1.375, 1.5)
  p.floor_band_m = 0.1;  // [0.1, 0.2): layer 2 [0, 0.125)
  r = projectToGrid2D(g, p);
  EXPECT_EQ(r.band_k_begin, 3);
  EXPECT_EQ(r.band_k_end, 14);
  EXPECT_EQ(r.floor_k_begin, 2);
  EXPECT_EQ(r.floor_k_end, 3);
  EXPECT_EQ(r.grid.width, 8);
  EXPECT_EQ(r.grid.height, 8);
  EXPECT_DOUBLE_EQ(r.grid.resolution_m, 0.125);
  EXPECT_EQ(r.grid.origin_m, Eigen::Vector2d(1.0, 2.0));
  EXPECT_EQ(r.unknown, 64u);
}

TEST(Projection, HandMadeColumns) {
  VoxelGrid g(handGrid());
  const int kFloor = 2, kBand0 = 3, kBand1 = 14;
  // (0,0): floor seen, band clear -> Empty.
  g.setState({0, 0, kFloor}, VoxelState::Occupied);
  column(g, 0, 0, kBand0, kBand1, VoxelState::Empty);
  // (1,0): floor seen, low obstacle in the first band layer -> Occupied.
  g.setState({1, 0, kFloor}, VoxelState::Occupied);
  column(g, 1, 0, kBand0, kBand1, VoxelState::Empty);
  g.setState({1, 0, kBand0}, VoxelState::Occupied);
  // (2,0): floor seen, band clear, overhang above the band -> Empty.
  g.setState({2, 0, kFloor}, VoxelState::Occupied);
  column(g, 2, 0, kBand0, kBand1, VoxelState::Empty);
  g.setState({2, 0, 15}, VoxelState::Occupied);
  // (3,0): band clear, floor never seen -> Unknown (Empty without require_floor).
  column(g, 3, 0, kBand0, kBand1, VoxelState::Empty);
  // (4,0): band clear, floor band observed empty (a hole, or grazing beams) -> Unknown.
  column(g, 4, 0, 1, kBand1, VoxelState::Empty);
  // (5,0): nothing observed -> Unknown.
  // (6,0): floor seen, band never observed -> Unknown.
  g.setState({6, 0, kFloor}, VoxelState::Occupied);
  // (7,0): obstacle in the top band layer -> Occupied; (7,1): just above it -> Empty.
  g.setState({7, 0, kFloor}, VoxelState::Occupied);
  g.setState({7, 0, 13}, VoxelState::Occupied);
  g.setState({7, 1, kFloor}, VoxelState::Occupied);
  g.setState({7, 1, 5}, VoxelState::Empty);
  g.setState({7, 1, 14}, VoxelState::Occupied);
  // (0,1): occupied only below the floor band (layer 0) -> floor not seen -> Unknown.
  g.setState({0, 1, 0}, VoxelState::Occupied);
  column(g, 0, 1, kBand0, kBand1, VoxelState::Empty);
  // (1,1): occupied in the lower floor layer, one empty band voxel -> Empty.
  g.setState({1, 1, 1}, VoxelState::Occupied);
  g.setState({1, 1, 8}, VoxelState::Empty);
  // (2,1): obstacle in the band with the rest unknown and no floor -> Occupied all the same.
  g.setState({2, 1, 9}, VoxelState::Occupied);

  const ProjectionResult r = projectToGrid2D(g, band());
  const Grid2D& m = r.grid;
  EXPECT_EQ(m.at(0, 0), Cell::Empty);
  EXPECT_EQ(m.at(1, 0), Cell::Occupied);
  EXPECT_EQ(m.at(2, 0), Cell::Empty);
  EXPECT_EQ(m.at(3, 0), Cell::Unknown);
  EXPECT_EQ(m.at(4, 0), Cell::Unknown);
  EXPECT_EQ(m.at(5, 0), Cell::Unknown);
  EXPECT_EQ(m.at(6, 0), Cell::Unknown);
  EXPECT_EQ(m.at(7, 0), Cell::Occupied);
  EXPECT_EQ(m.at(7, 1), Cell::Empty);
  EXPECT_EQ(m.at(0, 1), Cell::Unknown);
  EXPECT_EQ(m.at(1, 1), Cell::Empty);
  EXPECT_EQ(m.at(2, 1), Cell::Occupied);
  EXPECT_EQ(r.occupied, 3u);
  EXPECT_EQ(r.empty, 4u);
  EXPECT_EQ(r.unknown, 64u - 7u);
  // Row 0 is the lowest y: cell (1,0) covers x in [1.125, 1.25), y in [2, 2.125).
  EXPECT_EQ(m.cellOf(Eigen::Vector2d(1.2, 2.1)), Eigen::Vector2i(1, 0));

  ProjectionConfig no_floor = band();
  no_floor.require_floor = false;
  const Grid2D m2 = projectToGrid2D(g, no_floor).grid;
  EXPECT_EQ(m2.at(3, 0), Cell::Empty);
  EXPECT_EQ(m2.at(4, 0), Cell::Empty);
  EXPECT_EQ(m2.at(0, 1), Cell::Empty);
  EXPECT_EQ(m2.at(5, 0), Cell::Unknown);
  EXPECT_EQ(m2.at(6, 0), Cell::Unknown);
  EXPECT_EQ(m2.at(1, 0), Cell::Occupied);
  // A taller robot collides with the overhang.
  ProjectionConfig tall = band();
  tall.z_max_m = 2.0;
  EXPECT_EQ(projectToGrid2D(g, tall).grid.at(2, 0), Cell::Occupied);
}

TEST(Projection, ScannedRoomFloorObstaclesShadowsAndOverhang) {
  VoxelGridConfig c;
  c.origin_m = Eigen::Vector3d(-3.5, -3.0, -0.5);
  c.size_m = Eigen::Vector3d(8.0, 6.5, 3.5);
  c.resolution_m = 0.1;
  VoxelGrid g(c);
  const test::Room room;
  const Eigen::Vector3d o(0.125, 0.25, 1.0);
  g.insertScan(test::scanRoom(room, o, 240, 320), o);
  ProjectionConfig p;
  p.z_min_m = 0.05;
  p.z_max_m = 1.5;
  p.floor_band_m = 0.15;
  const ProjectionResult r = projectToGrid2D(g, p);
  const Grid2D& m = r.grid;
  const auto at = [&](double x, double y) {
    const Eigen::Vector2i q = m.cellOf(Eigen::Vector2d(x, y));
    return m.at(q.x(), q.y());
  };
  EXPECT_EQ(at(1.3, -1.0), Cell::Empty);      // floor in front of the sensor
  EXPECT_EQ(at(1.8, -0.2), Cell::Occupied);   // the low box (its top is seen)
  EXPECT_EQ(at(1.52, -0.2), Cell::Occupied);  // its front face
  EXPECT_EQ(at(2.55, 1.15), Cell::Occupied);  // pillar's front face (its inside stays unknown)
  EXPECT_EQ(at(2.75, 1.15), Cell::Unknown);
  EXPECT_EQ(at(2.25, -0.25), Cell::Unknown);  // floor hidden behind the low box
  EXPECT_EQ(at(1.55, 1.95), Cell::Empty);     // under the shelf at 1.73 m: an overhang
  EXPECT_EQ(at(-1.0, 0.25), Cell::Unknown);   // behind the sensor
  EXPECT_EQ(r.occupied + r.empty + r.unknown, static_cast<std::size_t>(m.width) * m.height);
  EXPECT_GT(r.empty, 1000u);
  p.z_max_m = 2.0;
  EXPECT_EQ(projectToGrid2D(g, p).grid.at(m.cellOf({1.55, 1.95}).x(), m.cellOf({1.55, 1.95}).y()), Cell::Occupied);
}

TEST(Projection, BadConfigurationsAreRejected) {
  const VoxelGrid g(handGrid());
  ProjectionConfig p = band();
  p.z_max_m = p.z_min_m;
  EXPECT_THROW(projectToGrid2D(g, p), ConfigError);
  p = band();
  p.floor_band_m = -0.1;
  EXPECT_THROW(projectToGrid2D(g, p), ConfigError);
  p = band();
  p.z_min_m = 5.0;  // above the grid
  p.z_max_m = 6.0;
  EXPECT_THROW(projectToGrid2D(g, p), ConfigError);
  p = band();
  p.z_min_m = -0.25;  // floor band entirely below the grid
  EXPECT_THROW(projectToGrid2D(g, p), ConfigError);
  p.require_floor = false;
  EXPECT_NO_THROW(projectToGrid2D(g, p));
  p = band();
  p.z_min_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(projectToGrid2D(g, p), ConfigError);
}
