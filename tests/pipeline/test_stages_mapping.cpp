// mapping.occupancy, planning.plan and writers.grid: creation by name, bad configs, exact answers
// on a simulated wall and a hand-made grid, and the example pipeline on a simulated room.
#include <gtest/gtest.h>

#include <filesystem>

#include <cmath>

#include "camera/ModelConfig.hpp"
#include "io/RangeIO.hpp"
#include "mapping/MapIO.hpp"
#include "mapping/Projection.hpp"
#include "mapping/VoxelGrid.hpp"
#include "planning/CSpace.hpp"
#include "planning/Wavefront.hpp"
#include "sim/Scene.hpp"
#include "sim/Simulator.hpp"
#include "tests/pipeline/PipelineTestUtil.hpp"

namespace rangenav {
namespace {

const std::string kExamples = std::string(RANGENAV_SOURCE_DIR) + "/configs/pipelines/";

void expectConfigError(const std::string& type, const std::string& params, const std::string& key) {
  try {
    test::configuredStage(type, params);
    ADD_FAILURE() << type << " accepted " << params;
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("key '" + key + "'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("test.yaml:"), std::string::npos) << msg;
  }
}

TEST(StagesMapping, CreatedByName) {
  for (const std::string t : {"mapping.occupancy", "planning.plan", "writers.grid"}) {
    ASSERT_TRUE(isStageType(t)) << t;
    EXPECT_EQ(createStage(t)->info().type, t);
  }
  const std::string json = stagesJson();
  EXPECT_NE(json.find("\"robot_radius_m\""), std::string::npos);
  EXPECT_NE(json.find("\"z_min_m\""), std::string::npos);
}

TEST(StagesMapping, BadConfigs) {
  expectConfigError("mapping.occupancy", "{resolution_m: 0}", "resolution_m");
  expectConfigError("mapping.occupancy", "{min_m: [0, 0, 0], max_m: [1, 1, 0]}", "max_m");
  expectConfigError("mapping.occupancy", "{z_min_m: 1.0, z_max_m: 0.5}", "z_max_m");
  expectConfigError("mapping.occupancy", "{rpy_deg: [0, 0]}", "rpy_deg");
  expectConfigError("mapping.occupancy", "{min_m: [0, 0, 3], max_m: [1, 1, 4]}", "z_min_m");
  expectConfigError("mapping.occupancy", "{insertion: every_beam}", "insertion");
  expectConfigError("planning.plan", "{robot_radius_m: -0.1}", "robot_radius_m");
  expectConfigError("planning.plan", "{vision_weight: -1}", "vision_weight");
  expectConfigError("planning.plan", "{robot_radius_m: 0.5, clearance_cap_m: 0.4}", "clearance_cap_m");
  expectConfigError("planning.plan", "{goal_m: [1, 2, 3]}", "goal_m");
  expectConfigError("writers.grid", "{filename: map.pgm}", "filename");
  expectConfigError("writers.grid", "{safe_map: safe.png}", "safe_map");
  expectConfigError("writers.grid", "{bogus: 1}", "bogus");
}

// A wall perpendicular to the scanner axis at 2.05 m; the scanner 1 m above the ground looking
// along world +x (sensor z -> x, x -> y, y -> z). With 0.1 m cells from x = -0.5 the wall lies in
// column 25 (x in [2.0, 2.1)); the beams carve the cells in front of it and nothing behind it.
TEST(StagesMapping, OccupancyMarksSimulatedWall) {
  const ScannerParams model = profile("perceptron5000-paper");
  const SimResult sim = simulate(loadScene("flat-target:2.05"), ScannerModel(model), SimOptions{});
  PipelineData d;
  d.source = "wall";
  d.cloud = sim.truth_xyz;
  d.model = model;
  auto s = test::configuredStage("mapping.occupancy",
                                 "{position_m: [0, 0, 1], rpy_deg: [90, 0, 90], resolution_m: 0.1, min_m: [-0.5, -1.5, 0], "
                                 "max_m: [3.5, 1.5, 2], z_min_m: 0.8, z_max_m: 1.2, require_floor: false}");
  const DataPtr out = test::runStage(*s, d);
  ASSERT_TRUE(out->grid);
  const Grid2D& g = *out->grid;
  ASSERT_EQ(g.width, 40);
  ASSERT_EQ(g.height, 30);
  EXPECT_EQ(out->results["mapping.occupancy"]["beam_origins"], "exit_points");
  std::size_t occupied = 0;
  for (int r = 0; r < g.height; ++r)
    for (int c = 0; c < g.width; ++c) {
      const double y = g.cellCentre(c, r).y();
      if (g.at(c, r) == Cell::Occupied) {
        ++occupied;
        EXPECT_EQ(c, 25) << "row " << r;
      }
      if (std::abs(y) < 0.45) {
        if (c == 25) {
          EXPECT_EQ(g.at(c, r), Cell::Occupied) << "row " << r;
        } else if (c > 25) {
          EXPECT_EQ(g.at(c, r), Cell::Unknown) << c << "," << r;
        }
      }
      if (std::abs(y) < 0.15 && c >= 6 && c <= 23) {
        EXPECT_EQ(g.at(c, r), Cell::Empty) << c << "," << r;
      }
    }
  EXPECT_GE(occupied, 10u);
  EXPECT_EQ(out->results["mapping.occupancy"]["occupied_cells"].get<std::size_t>(), occupied);
}

// insertion: discretized gives the grid of VoxelGrid's InsertMode::Discretized with the same
// pose, box and exit points, projected with the same band (and fewer rays than beams).
TEST(StagesMapping, OccupancyDiscretizedEqualsLibraryInsertion) {
  const ScannerParams params = profile("perceptron5000-paper");
  const ScannerModel model(params);
  const SimResult sim = simulate(loadScene("flat-target:2.05"), model, SimOptions{});
  PipelineData d;
  d.source = "wall";
  d.cloud = sim.truth_xyz;
  d.model = params;
  auto s = test::configuredStage("mapping.occupancy",
                                 "{position_m: [0, 0, 1], rpy_deg: [90, 0, 90], resolution_m: 0.1, min_m: [-0.5, -1.5, 0], "
                                 "max_m: [3.5, 1.5, 2], z_min_m: 0.8, z_max_m: 1.2, require_floor: false, "
                                 "insertion: discretized}");
  const DataPtr out = test::runStage(*s, d);
  ASSERT_TRUE(out->grid);
  EXPECT_EQ(out->results["mapping.occupancy"]["insertion"], "discretized");

  VoxelGridConfig vc;
  vc.origin_m = Eigen::Vector3d(-0.5, -1.5, 0.0);
  vc.size_m = Eigen::Vector3d(4.0, 3.0, 2.0);
  vc.resolution_m = 0.1;
  VoxelGrid vg(vc);
  std::vector<Eigen::Vector3d> origins(sim.truth_xyz.size());
  for (int r = 0; r < sim.truth_xyz.rows; ++r)
    for (int c = 0; c < sim.truth_xyz.cols; ++c)
      origins[static_cast<std::size_t>(r) * sim.truth_xyz.cols + c] = model.ray(r, c).origin;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = rotationFromRpy(90.0 * M_PI / 180.0, 0.0, 90.0 * M_PI / 180.0);
  T.translation() = Eigen::Vector3d(0, 0, 1);
  ScanInsertOptions o;
  o.mode = InsertMode::Discretized;
  const ScanInsertResult ins = vg.insertScan(sim.truth_xyz, origins, T, o);
  const ProjectionResult want = projectToGrid2D(vg, ProjectionConfig{0.8, 1.2, 0.15, false});
  EXPECT_EQ(out->results["mapping.occupancy"]["rays"].get<std::size_t>(), ins.rays);
  EXPECT_LT(ins.rays * 10, ins.beams);
  ASSERT_EQ(out->grid->cells.size(), want.grid.cells.size());
  EXPECT_TRUE(out->grid->cells == want.grid.cells);
  EXPECT_GE(want.occupied, 10u);
}

Grid2D handGrid() {
  Grid2D g(40, 30, 0.1, Cell::Empty);
  g.origin_m = Eigen::Vector2d(-1.0, 0.0);
  for (int r = 0; r < 22; ++r) g.at(20, r) = Cell::Occupied;  // a wall with a gap at the top
  for (int c = 30; c < 35; ++c)
    for (int r = 5; r < 10; ++r) g.at(c, r) = Cell::Unknown;
  return g;
}

TEST(StagesMapping, PlanEqualsLibraryWavefront) {
  PipelineData d;
  d.source = "hand";
  d.grid = handGrid();
  auto s = test::configuredStage("planning.plan",
                                 "{start_m: [-0.45, 0.25], goal_m: [2.75, 0.35], robot_radius_m: 0.2, blind_radius_m: 0.5, "
                                 "clearance_cap_m: 1.0, clearance_weight: 2.0, preferred_clearance_m: 0.5, vision_weight: 1.0}");
  const DataPtr out = test::runStage(*s, d);
  const CSpace cs = classifyCSpace(*d.grid, CSpaceConfig{0.2, 0.5, 1.0});
  WavefrontConfig wc;
  wc.clearance_weight = 2.0;
  wc.preferred_clearance_m = 0.5;
  wc.vision_weight = 1.0;
  const Eigen::Vector2i start(5, 2), goal(37, 3);  // floor((x + 1) / 0.1), floor(y / 0.1)
  const PlanResult ref = planWavefront(cs, start, goal, wc);
  ASSERT_TRUE(ref.reachable);
  ASSERT_TRUE(out->cspace);
  EXPECT_EQ(out->cspace->classes, cs.classes);
  ASSERT_EQ(out->path.size(), ref.path.size());
  for (std::size_t i = 0; i < ref.path.size(); ++i) EXPECT_EQ(out->path[i], ref.path[i]) << i;
  const auto& j = out->results["planning.plan"];
  EXPECT_TRUE(j["reachable"].get<bool>());
  EXPECT_DOUBLE_EQ(j["length_m"].get<double>(), ref.length_m);
  EXPECT_DOUBLE_EQ(j["cost"].get<double>(), ref.cost);
  EXPECT_EQ(j["path_cells"].front(), nlohmann::json({5, 2}));
  EXPECT_EQ(j["path_cells"].back(), nlohmann::json({37, 3}));
  // The path must go round the wall through the gap at the top (rows >= 22).
  int max_row = 0;
  for (const auto& c : out->path) max_row = std::max(max_row, c.y());
  EXPECT_GE(max_row, 22);
}

TEST(StagesMapping, PlanRejectsStartOrGoalOutsideGrid) {
  PipelineData d;
  d.source = "hand";
  d.grid = handGrid();
  auto s = test::configuredStage("planning.plan", "{start_m: [-1.05, 0.5], goal_m: [2.0, 0.5]}");
  EXPECT_THROW(test::runStage(*s, d), InputError);
  auto g = test::configuredStage("planning.plan", "{start_m: [0.0, 0.5], goal_m: [2.0, 3.0]}");
  try {
    test::runStage(*g, d);
    ADD_FAILURE() << "goal outside accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("goal_m"), std::string::npos) << e.what();
  }
  PipelineData none;
  none.source = "nogrid";
  EXPECT_THROW(test::runStage(*g, none), InputError);
}

TEST(StagesMapping, GridWriterWritesMapSafeMapAndPath) {
  const std::string dir = test::tmpDir("gridwriter");
  PipelineData d;
  d.source = "hand";
  d.grid = handGrid();
  auto plan = test::configuredStage("planning.plan", "{start_m: [-0.45, 0.25], goal_m: [2.75, 0.35], robot_radius_m: 0.2}");
  const DataPtr planned = test::runStage(*plan, d);
  auto w = test::configuredStage("writers.grid", "{filename: m.map.yaml, safe_map: m.safe.pgm, path: m.path.json}");
  {
    // A run that never commits leaves an earlier run's map image as it was.
    test::writeText(dir + "/m.map.pgm", "earlier run");
    StagedOutputs outs;
    StageContext ctx(dir, "m", "test.yaml", outs);
    w->process({planned}, ctx);
  }
  EXPECT_EQ(test::slurp(dir + "/m.map.pgm"), "earlier run");
  std::filesystem::remove(dir + "/m.map.pgm");
  {
    StagedOutputs outs;
    StageContext ctx(dir, "m", "test.yaml", outs);
    w->process({planned}, ctx);
    EXPECT_FALSE(test::fileExists(dir + "/m.map.pgm"));  // staged, not yet committed
    outs.commit();
  }
  const RosMap map = readRosMap(dir + "/m.map.yaml");
  EXPECT_EQ(map.grid.width, d.grid->width);
  EXPECT_EQ(map.grid.height, d.grid->height);
  EXPECT_DOUBLE_EQ(map.grid.resolution_m, 0.1);
  EXPECT_DOUBLE_EQ(map.grid.origin_m.x(), -1.0);
  EXPECT_EQ(map.grid.cells, d.grid->cells);
  const PgmImage safe = rangenav::parsePgm(test::slurp(dir + "/m.safe.pgm"), "m.safe.pgm");
  const PgmImage expect = safeMapImage(*planned->cspace);
  EXPECT_EQ(safe.width, expect.width);
  EXPECT_EQ(safe.pixels, expect.pixels);
  const auto j = nlohmann::json::parse(test::slurp(dir + "/m.path.json"));
  ASSERT_EQ(j["cells"].size(), planned->path.size());
  EXPECT_EQ(j["cells"].back(), nlohmann::json({37, 3}));
  EXPECT_NEAR(j["points_m"].back()[0].get<double>(), 2.75, 1e-12);
  // Without planning.plan upstream the map alone can be written; asking for a path is an error.
  auto mapOnly = test::configuredStage("writers.grid", "{safe_map: '', path: ''}");
  StagedOutputs outs;
  StageContext ctx(dir, "n", "test.yaml", outs);
  EXPECT_NO_THROW(mapOnly->process({std::make_shared<PipelineData>(d)}, ctx));
  EXPECT_THROW(w->process({std::make_shared<PipelineData>(d)}, ctx), InputError);
}

TEST(StagesMapping, ExamplePipelineOnSimulatedRoom) {
  const std::string dir = test::tmpDir("ex_occ");
  SimOptions o;
  o.noise_m = 0.002;
  o.seed = 3;
  const SimResult sim = simulate(loadScene("calibration-room"), ScannerModel(profile("perceptron5000-paper")), o);
  writeRangeImage(dir + "/room.range", sim.image);
  const RunResult r = runPipeline(loadPipeline(kExamples + "range-occupancy-plan.yaml"), RunOptions{dir + "/room.range", dir + "/out"});
  EXPECT_EQ(r.outputs.size(), 5u);
  const RosMap map = readRosMap(dir + "/out/room.map.yaml");
  const Grid2D& g = map.grid;
  ASSERT_EQ(g.width, 70);
  ASSERT_EQ(g.height, 60);
  // The back wall (world x = 5.6, a cell boundary) is occupied at y = 0 on one side of it; the
  // side walls at y = +-2.3 (also boundaries) at x = 4.5; the floor just in front of the back wall
  // between the boxes' shadows is seen and clear.
  auto occ = [&](double x, double y) { const auto c = g.cellOf({x, y}); return g.at(c.x(), c.y()) == Cell::Occupied; };
  EXPECT_TRUE(occ(5.55, 0.05) || occ(5.65, 0.05));
  EXPECT_TRUE(occ(4.55, 2.25) || occ(4.55, 2.35));
  EXPECT_TRUE(occ(4.55, -2.25) || occ(4.55, -2.35));
  const auto c = g.cellOf({5.25, 0.05});
  EXPECT_EQ(g.at(c.x(), c.y()), Cell::Empty);
  // Box 10 stands on the floor at (3.6, -0.85): occupied.
  bool box = false;
  for (double x = 3.05; x < 3.7; x += 0.1)
    for (double y = -1.05; y < -0.65; y += 0.1) box = box || occ(x, y);
  EXPECT_TRUE(box);
  const auto path = nlohmann::json::parse(test::slurp(dir + "/out/room.path.json"));
  ASSERT_TRUE(path["reachable"].get<bool>());
  EXPECT_EQ(path["cells"].front(), nlohmann::json({10, 30}));  // (0.5, 0.0) m
  EXPECT_EQ(path["cells"].back(), nlohmann::json({35, 30}));   // (3.0, 0.0) m
  const auto sum = nlohmann::json::parse(test::slurp(dir + "/out/room.summary.json"));
  EXPECT_EQ(sum["results"]["occupancy"]["beam_origins"], "exit_points");
  EXPECT_GT(sum["results"]["occupancy"]["occupied_cells"].get<std::size_t>(), 50u);
  const auto& plan = sum["results"]["plan"];
  EXPECT_GT(plan["physical_safe_cells"].get<std::size_t>(), 0u);
  EXPECT_EQ(plan["collision_cells"].get<std::size_t>() + plan["physical_safe_cells"].get<std::size_t>() +
                plan["vision_safe_cells"].get<std::size_t>() + plan["unknown_cells"].get<std::size_t>(),
            70u * 60u);
  EXPECT_TRUE(test::fileExists(dir + "/out/room.safe.ppm"));
}

}  // namespace
}  // namespace rangenav
