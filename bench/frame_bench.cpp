/// \file frame_bench.cpp
/// One navigation frame, in process, as configs/pipelines/range-occupancy-plan.yaml runs it: the
/// raw 512 x 512 range image of the built-in calibration room -> organized cloud (conversion
/// table) -> occupancy update at 10 cm with every pixel's beam from its exit point p_n ->
/// height-band projection -> incremental C-space update of the cells whose inputs changed ->
/// NF1 plan from start to goal. Target: <= 20 ms on one core.
///
/// The frame is the second one of a drive: the map already holds the frame taken 0.3 m back
/// (inserted untimed before every iteration), so the update, the changed box and the plan are
/// those of a robot that moved. Built once, as a pipeline instance would: the model, its
/// conversion table and the exit points (H1's table cache gives the pipeline the same). The
/// counters are the median per-step times [ms] and the map's size; the label names the voxel
/// walk kernel and the insertion mode. range(0): InsertMode (0 exact, 1 discretized); range(1):
/// VoxelWalkKernel (0 auto, 2 AVX2: the figure for CPUs without AVX-512). Step times are thread
/// CPU times (the machine is shared). cells_differ_vs_exact / voxels_differ_vs_exact: the
/// frame's 2-D grid and voxels against the same two frames inserted in Exact mode.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <ctime>
#include <string>
#include <vector>

#include "camera/ConversionTable.hpp"
#include "camera/ModelConfig.hpp"
#include "camera/ScannerModel.hpp"
#include "mapping/Projection.hpp"
#include "mapping/VoxelGrid.hpp"
#include "planning/CSpace.hpp"
#include "planning/Wavefront.hpp"
#include "sim/Scene.hpp"
#include "sim/Simulator.hpp"

namespace {

using namespace rangenav;

/// The pose of range-occupancy-plan.yaml: 1.5 m above the floor, rpy (98, 0, 90) deg, z-up world.
Eigen::Isometry3d pipelinePose(double forward_m) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = rotationFromRpy(98.0 * M_PI / 180.0, 0.0, 90.0 * M_PI / 180.0);
  T.translation() = Eigen::Vector3d(forward_m, 0.0, 1.5);
  return T;
}

struct FrameSetup {
  ScannerModel model{profile("perceptron5000-paper")};
  ConversionTable table{model};
  std::vector<Eigen::Vector3d> exit_points;  ///< p_n per pixel, sensor frame
  RangeImage image_a, image_b;               ///< at x = 0 m and x = 0.3 m
  Eigen::Isometry3d T_a = pipelinePose(0.0), T_b = pipelinePose(0.3);
  VoxelGridConfig vcfg;
  ProjectionConfig pcfg;
  CSpaceConfig ccfg{0.25, 1.0, 1.0};
  Eigen::Vector2d start_m{0.8, 0.0}, goal_m{3.0, 0.0};

  FrameSetup() {
    exit_points.resize(static_cast<std::size_t>(model.params().rows) * model.params().cols);
    for (int r = 0; r < model.params().rows; ++r)
      for (int c = 0; c < model.params().cols; ++c)
        exit_points[static_cast<std::size_t>(r) * model.params().cols + c] = model.ray(r, c).origin;
    // The scene's own frame holds the sensor at T_a (the pipeline file's comment): map the
    // robot's move into it.
    const Scene scene = loadScene("calibration-room");
    const Eigen::Isometry3d T_scene_world = scene.T_world_sensor * T_a.inverse();
    const Simulator sim(model);
    image_a = sim.run(scene, T_scene_world * T_a).image;
    image_b = sim.run(scene, T_scene_world * T_b).image;
    vcfg.origin_m = Eigen::Vector3d(-0.5, -3.0, -0.3);
    vcfg.size_m = Eigen::Vector3d(7.0, 6.0, 2.3);
    vcfg.resolution_m = 0.1;
    pcfg.z_min_m = 0.1;
    pcfg.z_max_m = 1.5;
    pcfg.floor_band_m = 0.15;
  }
};

const FrameSetup& setup() {
  static const FrameSetup s;
  return s;
}

/// Bounding box of the cells that differ between two grids of the same size (empty if none).
CellBox changedCells(const Grid2D& before, const Grid2D& after) {
  CellBox b{after.width, after.height, -1, -1};
  for (int y = 0; y < after.height; ++y) {
    const Cell* p = before.cells.data() + static_cast<std::size_t>(y) * after.width;
    const Cell* q = after.cells.data() + static_cast<std::size_t>(y) * after.width;
    for (int x = 0; x < after.width; ++x)
      if (p[x] != q[x]) {
        b.col_min = std::min(b.col_min, x), b.col_max = std::max(b.col_max, x);
        b.row_min = std::min(b.row_min, y), b.row_max = std::max(b.row_max, y);
      }
  }
  return b;
}

void BM_Frame(benchmark::State& state) {
  const FrameSetup& s = setup();
  ScanInsertOptions opts;
  opts.mode = static_cast<InsertMode>(state.range(0));
  opts.kernel = static_cast<VoxelWalkKernel>(state.range(1));
  if (!voxelWalkKernelSupported(opts.kernel)) {
    state.SkipWithError((std::string("no ") + toString(opts.kernel) + " walk on this CPU").c_str());
    return;
  }
  // The map after frame A (the state every timed frame starts from).
  OrganizedCloud cloud;
  s.table.convert(s.image_a, cloud);
  VoxelGrid map_a(s.vcfg);
  map_a.insertScan(cloud, s.exit_points, s.T_a, opts);
  const Grid2D grid_a = projectToGrid2D(map_a, s.pcfg).grid;
  const CSpace cs_a = classifyCSpace(grid_a, s.ccfg);
  const Eigen::Vector2i start = grid_a.cellOf(s.start_m), goal = grid_a.cellOf(s.goal_m);

  VoxelGrid map = map_a;
  CSpace cs = cs_a;
  std::vector<double> t_conv, t_ins, t_proj, t_cs, t_plan, t_all;
  ScanInsertResult ins;
  PlanResult plan;
  CellBox changed;
  // Thread CPU time per step: the machine is shared, and the frame runs on one thread.
  struct Clock {
    static double now() {
      timespec ts{};
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
      return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
    }
  };
  auto ms = [](double a, double b) { return 1e3 * (b - a); };
  for (auto _ : state) {
    state.PauseTiming();
    map = map_a;
    cs = cs_a;
    state.ResumeTiming();
    const auto t0 = Clock::now();
    s.table.convert(s.image_b, cloud);  // raw image -> cloud
    const auto t1 = Clock::now();
    ins = map.insertScan(cloud, s.exit_points, s.T_b, opts);  // occupancy update, beams from p_n
    const auto t2 = Clock::now();
    const Grid2D grid = projectToGrid2D(map, s.pcfg).grid;  // height band -> 2-D grid
    const auto t3 = Clock::now();
    changed = changedCells(grid_a, grid);
    updateCSpace(cs, grid, changed);  // only cells whose inputs changed
    const auto t4 = Clock::now();
    plan = planWavefront(cs, start, goal);  // NF1
    const auto t5 = Clock::now();
    benchmark::DoNotOptimize(plan.path.data());
    t_conv.push_back(ms(t0, t1));
    t_ins.push_back(ms(t1, t2));
    t_proj.push_back(ms(t2, t3));
    t_cs.push_back(ms(t3, t4));
    t_plan.push_back(ms(t4, t5));
    t_all.push_back(ms(t0, t5));
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
  };
  state.SetLabel(std::string("kernel=") + toString(ins.kernel) +
                 (opts.mode == InsertMode::Exact ? " exact" : " discretized") + (plan.reachable ? " reachable" : " no-path") +
                 " cspace=" + toString(cspaceKernelAuto()));
  state.counters["frame_ms"] = median(t_all);
  state.counters["convert_ms"] = median(t_conv);
  state.counters["insert_ms"] = median(t_ins);
  state.counters["project_ms"] = median(t_proj);
  state.counters["cspace_ms"] = median(t_cs);
  state.counters["plan_ms"] = median(t_plan);
  state.counters["rays"] = static_cast<double>(ins.rays);
  state.counters["covered"] = static_cast<double>(ins.covered);  // Exact mode: beams the tiles did not walk
  state.counters["changed_cells"] =
      changed.empty() ? 0.0 : static_cast<double>(changed.col_max - changed.col_min + 1) * (changed.row_max - changed.row_min + 1);
  state.counters["grid_cells"] = static_cast<double>(cs.classes.size());
  // How far the frame's maps are from the exact insertion's: 2-D cells and voxels whose state differs.
  {
    ScanInsertOptions exact = opts;
    exact.mode = InsertMode::Exact;
    s.table.convert(s.image_a, cloud);
    VoxelGrid ref(s.vcfg);
    ref.insertScan(cloud, s.exit_points, s.T_a, exact);
    s.table.convert(s.image_b, cloud);
    ref.insertScan(cloud, s.exit_points, s.T_b, exact);
    const Grid2D g_ref = projectToGrid2D(ref, s.pcfg).grid, g = projectToGrid2D(map, s.pcfg).grid;
    std::size_t cells = 0, voxels = 0, known = 0;
    for (std::size_t i = 0; i < g.cells.size(); ++i) cells += g.cells[i] != g_ref.cells[i];
    const Eigen::Vector3i& n = map.dims();
    for (int k = 0; k < n.z(); ++k)
      for (int j = 0; j < n.y(); ++j)
        for (int i = 0; i < n.x(); ++i) {
          const Eigen::Vector3i v(i, j, k);
          known += ref.state(v) != VoxelState::Unknown;
          voxels += map.state(v) != ref.state(v);
        }
    state.counters["cells_differ_vs_exact"] = static_cast<double>(cells);
    state.counters["voxels_differ_vs_exact"] = static_cast<double>(voxels);
    state.counters["voxels_known_exact"] = static_cast<double>(known);
  }
}

}  // namespace

BENCHMARK(BM_Frame)
    ->ArgNames({"mode", "kernel"})
    ->ArgsProduct({{0, 1}, {0, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
