/// \file planning_bench.cpp
/// Configuration-space classification, incremental update and NF1 wavefront on a 1024 x 1024
/// office-like map (5 cm cells: rooms, doors, furniture; known = what a robot saw from a few
/// places, the rest unknown). Targets (one core): full classification with R_blind = 60 cells
/// <= 50 ms; incremental update in proportion to the changed box; NF1 <= 10 ms.
#include <benchmark/benchmark.h>

#include <random>
#include <string>

#include "mapping/Grid2D.hpp"
#include "planning/CSpace.hpp"
#include "planning/Wavefront.hpp"

namespace {

using namespace rangenav;

constexpr int kSize = 1024;
/// The wavefront has no hand-written SIMD: plain C++ built for the x86-64 baseline, which the
/// compiler vectorises with SSE2 where it can. The C-space benchmarks take the kernel as an
/// argument (0 Auto, 1 Scalar, 2 AVX2; see CSpaceKernel) and name the one that ran.
constexpr const char* kKernelLabel = "kernel=sse2 (compiler-vectorised, no run-time dispatch)";
constexpr double kRes = 0.05;  // [m]

Grid2D makeOfficeMap(unsigned seed) {
  std::mt19937 rng(seed);
  Grid2D truth(kSize, kSize, kRes, Cell::Empty);
  // Rooms of 128 x 128 cells, walls 2 cells thick, a 24-cell door in every wall.
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const bool wall_x = x % 128 < 2, wall_y = y % 128 < 2;
      const bool door_x = wall_x && (y % 128) >= 52 && (y % 128) < 76;
      const bool door_y = wall_y && (x % 128) >= 52 && (x % 128) < 76;
      if ((wall_x && !door_x) || (wall_y && !door_y)) truth.at(x, y) = Cell::Occupied;
    }
  // Furniture: random boxes.
  std::uniform_int_distribution<int> pos(0, kSize - 1), len(4, 24);
  for (int k = 0; k < 400; ++k) {
    const int x0 = pos(rng), y0 = pos(rng), w = len(rng), h = len(rng);
    for (int y = y0; y < std::min(kSize, y0 + h); ++y)
      for (int x = x0; x < std::min(kSize, x0 + w); ++x) truth.at(x, y) = Cell::Occupied;
  }
  // Known: cells within 180 cells of a few viewpoints, as if imaged; the rest unknown.
  Grid2D g = truth;
  std::fill(g.cells.begin(), g.cells.end(), Cell::Unknown);
  const int views[][2] = {{100, 100}, {300, 180}, {500, 260}, {620, 480}, {700, 700}, {420, 640}, {200, 520}};
  for (const auto& v : views)
    for (int y = std::max(0, v[1] - 180); y < std::min(kSize, v[1] + 180); ++y)
      for (int x = std::max(0, v[0] - 180); x < std::min(kSize, v[0] + 180); ++x)
        if ((x - v[0]) * (x - v[0]) + (y - v[1]) * (y - v[1]) <= 180 * 180) g.at(x, y) = truth.at(x, y);
  return g;
}

CSpaceConfig benchConfig() {
  CSpaceConfig c;
  c.robot_radius_m = 0.30;          // 6 cells
  c.blind_radius_m = 60 * kRes;     // 60 cells
  c.clearance_cap_m = 1.0;          // 20 cells
  return c;
}

const Grid2D& officeMap() {
  static const Grid2D g = makeOfficeMap(5);
  return g;
}

/// The C-space kernel of argument `k` (0 Auto, 1 Scalar, 2 AVX2); labels the benchmark with the
/// kernel that runs (Auto resolved). False (benchmark skipped) when the CPU lacks it.
bool useCSpaceKernel(benchmark::State& state, std::int64_t k, CSpaceConfig& cfg) {
  cfg.kernel = static_cast<CSpaceKernel>(k);
  if (!cspaceKernelSupported(cfg.kernel)) {
    state.SkipWithError("C-space kernel not supported on this CPU");
    return false;
  }
  const CSpaceKernel ran = cfg.kernel == CSpaceKernel::Auto ? cspaceKernelAuto() : cfg.kernel;
  state.SetLabel(std::string("kernel=") + toString(ran) + (cfg.kernel == CSpaceKernel::Auto ? " (auto)" : ""));
  return true;
}

void BM_ClassifyCSpace1024(benchmark::State& state) {
  const Grid2D& g = officeMap();
  CSpaceConfig cfg = benchConfig();
  if (!useCSpaceKernel(state, state.range(0), cfg)) return;
  for (auto _ : state) {
    CSpace cs = classifyCSpace(g, cfg);
    benchmark::DoNotOptimize(cs.classes.data());
  }
  const CSpace cs = classifyCSpace(g, cfg);
  std::size_t counts[4] = {0, 0, 0, 0};
  for (auto c : cs.classes) ++counts[static_cast<int>(c)];
  state.counters["collision"] = static_cast<double>(counts[0]);
  state.counters["physical_safe"] = static_cast<double>(counts[1]);
  state.counters["vision_safe"] = static_cast<double>(counts[2]);
  state.counters["unknown"] = static_cast<double>(counts[3]);
}
BENCHMARK(BM_ClassifyCSpace1024)->ArgName("kernel")->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

/// Incremental update after a "scan" revealing a square of `range(0)` cells at a frontier.
void BM_UpdateCSpace(benchmark::State& state) {
  const int side = static_cast<int>(state.range(0));
  Grid2D g = officeMap();
  CSpaceConfig cfg = benchConfig();
  if (!useCSpaceKernel(state, state.range(1), cfg)) return;
  CSpace cs = classifyCSpace(g, cfg);
  const Grid2D truth = makeOfficeMap(5);
  const CellBox box{800 - side / 2, 500 - side / 2, 800 - side / 2 + side - 1, 500 - side / 2 + side - 1};
  bool reveal = true;
  for (auto _ : state) {
    state.PauseTiming();
    for (int y = box.row_min; y <= box.row_max; ++y)
      for (int x = box.col_min; x <= box.col_max; ++x)
        g.at(x, y) = reveal ? (truth.at(x, y) == Cell::Occupied ? Cell::Occupied : Cell::Empty) : Cell::Unknown;
    reveal = !reveal;
    state.ResumeTiming();
    updateCSpace(cs, g, box);
    benchmark::DoNotOptimize(cs.classes.data());
  }
  const CellBox a = affectedBox(cs, box);
  state.counters["changed_cells"] = static_cast<double>(side) * side;
  state.counters["recomputed_cells"] = static_cast<double>(a.col_max - a.col_min + 1) * (a.row_max - a.row_min + 1);
}
BENCHMARK(BM_UpdateCSpace)
    ->ArgNames({"", "kernel"})
    ->ArgsProduct({{1, 16, 64, 256}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond);

void BM_NF1Wavefront1024(benchmark::State& state) {
  state.SetLabel(kKernelLabel);
  // Full knowledge office map, no furniture-free guarantee: the goal is a plannable cell.
  Grid2D g = officeMap();
  for (auto& c : g.cells)
    if (c == Cell::Unknown) c = Cell::Empty;
  const CSpace cs = classifyCSpace(g, benchConfig());
  WavefrontConfig wc;
  if (state.range(0)) {
    wc.clearance_weight = 2.0;
    wc.preferred_clearance_m = 0.8;
    wc.vision_weight = 1.0;
  }
  Eigen::Vector2i goal(64, 64);
  while (!cs.plannable[cs.index(goal.x(), goal.y())]) goal.x() += 1;
  std::size_t reached = 0;
  NavigationFunction nf;  // reused, as a replanning loop would
  for (auto _ : state) {
    computeNavigationFunction(cs, goal, wc, nf);
    benchmark::DoNotOptimize(nf.potential.data());
  }
  reached = static_cast<std::size_t>(std::count_if(nf.potential.begin(), nf.potential.end(),  // padded
                                                   [](NavigationFunction::Potential p) { return p != NavigationFunction::kUnreached; }));
  state.counters["reached_cells"] = static_cast<double>(reached);
}
BENCHMARK(BM_NF1Wavefront1024)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

namespace {
/// NF1 on an empty n x n grid: cells per second against grid size (the 1024 x 1024 office map
/// reaches about 873 000 cells). Flat throughput from 128 to 1024 means the wavefront is bound
/// by its per-cell work, not by cache misses.
void BM_NF1Open(benchmark::State& state) {
  state.SetLabel(kKernelLabel);
  const int n = static_cast<int>(state.range(0));
  Grid2D g(n, n, 0.05, Cell::Empty);
  rangenav::CSpaceConfig c;
  c.robot_radius_m = 0.05;
  c.blind_radius_m = 0.1;
  c.clearance_cap_m = 0.2;
  const CSpace cs = classifyCSpace(g, c);
  NavigationFunction nf;
  for (auto _ : state) {
    computeNavigationFunction(cs, Eigen::Vector2i(n / 3, n / 3), WavefrontConfig{}, nf);
    benchmark::DoNotOptimize(nf.potential.data());
  }
  state.SetItemsProcessed(state.iterations() * n * n);
}
BENCHMARK(BM_NF1Open)->Arg(128)->Arg(1024)->Unit(benchmark::kMillisecond);
}  // namespace
