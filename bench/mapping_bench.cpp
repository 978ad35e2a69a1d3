// Scan insertion into the voxel grid against OctoMap's insertPointCloud on the same scan: a
// 640 x 480 fan (307 200 rays) from a fixed origin into a room of planes with three box
// obstacles (the scene of tests/mapping), at 5 cm and 10 cm. The argument is the resolution in cm.
// Both maps start empty in every iteration (built and torn down outside the timed region), and
// both apply the same fusion rule, so the results are the same voxels (see test_octomap_compare;
// BM_OctomapInsert also reports known_voxels and differ_voxels for the timed scan itself).
// OctoMap: insertPointCloud with its defaults (no max range, lazy_eval = false,
// discretize = false); Debian's liboctomap is built without OpenMP, so it runs on one core.
#include <benchmark/benchmark.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <memory>
#include <string>
#include <vector>

#include "mapping/VoxelGrid.hpp"
#include "tests/mapping/SyntheticRoom.hpp"

namespace {

using namespace rangenav;

struct Scene {
  Eigen::Vector3d origin{0.125, 0.25, 1.0};  // exact in float
  OrganizedCloud cloud;
  octomap::Pointcloud octo;
  Scene() {
    cloud = test::scanRoom(test::Room{}, origin, 480, 640);
    octo.reserve(cloud.size());
    for (const CloudPoint& p : cloud.points) octo.push_back(p.x, p.y, p.z);
  }
};

const Scene& scene() {
  static const Scene s;
  return s;
}

VoxelGridConfig roomGrid(double res) {
  VoxelGridConfig c;
  c.origin_m = Eigen::Vector3d(-3.5, -3.0, -0.5);  // aligned with OctoMap's grid at 5 and 10 cm
  c.size_m = Eigen::Vector3d(8.0, 6.5, 3.5);
  c.resolution_m = res;
  return c;
}

/// range(0): resolution [cm]; range(1): ScanInsertOptions::threads (1 = one core, 0 = oneTBB's
/// default); range(2): the walk kernel (VoxelWalkKernel: 0 auto, 1 scalar, 2 AVX2, 3 AVX-512;
/// skipped where the CPU lacks it); range(3): InsertMode (0 exact, 1 discretized).
void BM_VoxelInsert(benchmark::State& state) {
  const Scene& s = scene();
  const double res = static_cast<double>(state.range(0)) / 100.0;
  ScanInsertOptions opts;
  opts.threads = static_cast<std::size_t>(state.range(1));
  opts.kernel = static_cast<VoxelWalkKernel>(state.range(2));
  opts.mode = static_cast<InsertMode>(state.range(3));
  if (!voxelWalkKernelSupported(opts.kernel)) {
    state.SkipWithError((std::string("no ") + toString(opts.kernel) + " walk on this CPU").c_str());
    return;
  }
  VoxelGrid grid(roomGrid(res));
  ScanInsertResult r;
  for (auto _ : state) {
    state.PauseTiming();
    grid.clear();
    state.ResumeTiming();
    r = grid.insertScan(s.cloud, s.origin, opts);
    benchmark::DoNotOptimize(r);
  }
  state.SetLabel(std::string("kernel=") + toString(r.kernel) + (opts.mode == InsertMode::Exact ? " exact" : " discretized"));
  state.counters["rays"] = static_cast<double>(r.rays);
  state.counters["voxel_visits"] = static_cast<double>(r.voxels_traversed);
  state.counters["covered"] = static_cast<double>(r.covered);  // Exact mode: beams the tiles did not walk
  state.counters["beams_per_s"] = benchmark::Counter(static_cast<double>(s.cloud.size()),
                                                     benchmark::Counter::kIsIterationInvariantRate);
}

void BM_OctomapInsert(benchmark::State& state) {
  const Scene& s = scene();
  const double res = static_cast<double>(state.range(0)) / 100.0;
  const octomap::point3d origin(static_cast<float>(s.origin.x()), static_cast<float>(s.origin.y()),
                                static_cast<float>(s.origin.z()));
  std::unique_ptr<octomap::OcTree> tree;
  for (auto _ : state) {
    state.PauseTiming();
    tree = std::make_unique<octomap::OcTree>(res);  // the previous tree is freed here, untimed
    state.ResumeTiming();
    tree->insertPointCloud(s.octo, origin);
  }
  // The timed scan itself, checked: voxels whose state (OctoMap: past its occupancy threshold)
  // differs from the grid's after the same insertion. Untimed.
  VoxelGrid grid(roomGrid(res));
  grid.insertScan(s.cloud, s.origin);
  std::size_t known = 0, differ = 0;
  const Eigen::Vector3i& dims = grid.dims();
  for (int k = 0; k < dims.z(); ++k)
    for (int j = 0; j < dims.y(); ++j)
      for (int i = 0; i < dims.x(); ++i) {
        const Eigen::Vector3d c = grid.voxelCentre(Eigen::Vector3i(i, j, k));
        const octomap::OcTreeNode* n = tree->search(c.x(), c.y(), c.z());
        const VoxelState theirs =
            !n ? VoxelState::Unknown : (tree->isNodeOccupied(n) ? VoxelState::Occupied : VoxelState::Empty);
        const VoxelState ours = grid.state(Eigen::Vector3i(i, j, k));
        if (ours == VoxelState::Unknown && theirs == VoxelState::Unknown) continue;
        ++known;
        if (ours != theirs) ++differ;
      }
  state.counters["known_voxels"] = static_cast<double>(known);
  state.counters["differ_voxels"] = static_cast<double>(differ);
  state.counters["rays"] = static_cast<double>(s.cloud.size());
  state.counters["rays_per_s"] = benchmark::Counter(static_cast<double>(s.cloud.size()),
                                                    benchmark::Counter::kIsIterationInvariantRate);
}


/// The grid's insertion as it was before the AVX-512 walk (commit fb23d0b): hits stamped first,
/// then one traverseGridSegment per beam with a per-voxel scan stamp, on 8-byte voxels. Kept here
/// to measure the change side by side; single origin, no max range (the benchmark's case).
struct BaselineGrid {
  struct Voxel {
    float log_odds;
    std::uint32_t last_scan;
  };
  VoxelGridConfig cfg;
  Eigen::Vector3i dims;
  std::vector<Voxel> voxels;
  std::uint32_t scans = 0;
  explicit BaselineGrid(const VoxelGridConfig& c) : cfg(c) {
    for (int a = 0; a < 3; ++a) dims[a] = static_cast<int>(std::ceil(c.size_m[a] / c.resolution_m - 1e-9));
    voxels.assign(static_cast<std::size_t>(dims.prod()), Voxel{0.0f, 0});
  }
  void clear() {
    std::fill(voxels.begin(), voxels.end(), Voxel{0.0f, 0});
    scans = 0;
  }
  std::size_t insert(const OrganizedCloud& cloud, const Eigen::Vector3d& o) {
    const std::uint32_t scan = ++scans;
    const double inv = 1.0 / cfg.resolution_m;
    for (const CloudPoint& c : cloud.points) {
      const Eigen::Vector3d q = (Eigen::Vector3d(c.x, c.y, c.z) - cfg.origin_m) * inv;
      if (!(q.x() >= 0.0 && q.y() >= 0.0 && q.z() >= 0.0 && q.x() < dims.x() && q.y() < dims.y() && q.z() < dims.z()))
        continue;
      const std::size_t i = static_cast<std::size_t>(std::min(static_cast<int>(q.x()), dims.x() - 1)) +
                            static_cast<std::size_t>(dims.x()) *
                                (static_cast<std::size_t>(std::min(static_cast<int>(q.y()), dims.y() - 1)) +
                                 static_cast<std::size_t>(dims.y()) * static_cast<std::size_t>(std::min(static_cast<int>(q.z()), dims.z() - 1)));
      Voxel& x = voxels[i];
      if (x.last_scan != scan) {
        x.last_scan = scan;
        x.log_odds = std::min(x.log_odds + cfg.hit_log_odds, cfg.clamp_max_log_odds);
      }
    }
    std::size_t traversed = 0;
    const Eigen::Vector3d q0 = (o - cfg.origin_m) * inv;
    for (const CloudPoint& c : cloud.points) {
      traverseGridSegment(q0, (Eigen::Vector3d(c.x, c.y, c.z) - cfg.origin_m) * inv, dims,
                          [&](int, int, int, std::size_t idx) {
                            ++traversed;
                            Voxel& x = voxels[idx];
                            if (x.last_scan != scan) {
                              x.last_scan = scan;
                              x.log_odds = std::max(x.log_odds + cfg.miss_log_odds, cfg.clamp_min_log_odds);
                            }
                          });
    }
    return traversed;
  }
};

/// The insertions back to back in every iteration (grid, then OctoMap's full insertion, then the
/// pre-AVX-512 grid; with range(2) = 1 also OctoMap's discretized insertion), so that they see
/// the same machine load: the counters are the others' times over the grid's, from the medians
/// and from the minima of the per-iteration times. range(0): resolution [cm]; range(1):
/// ScanInsertOptions::threads; range(2): InsertMode (0 exact, 1 discretized). The reported time
/// is the grid's (manual time); the label names the walk kernel that ran. Per-iteration times are
/// thread CPU times with one thread (the machine is shared), wall times with several. range(3):
/// the walk kernel (VoxelWalkKernel; 2 = AVX2, the figure for CPUs without AVX-512).
void BM_VoxelVsOctomap(benchmark::State& state) {
  const Scene& s = scene();
  const double res = static_cast<double>(state.range(0)) / 100.0;
  ScanInsertOptions opts;
  opts.threads = static_cast<std::size_t>(state.range(1));
  opts.mode = static_cast<InsertMode>(state.range(2));
  opts.kernel = static_cast<VoxelWalkKernel>(state.range(3));
  if (!voxelWalkKernelSupported(opts.kernel)) {
    state.SkipWithError((std::string("no ") + toString(opts.kernel) + " walk on this CPU").c_str());
    return;
  }
  const bool discretized = opts.mode == InsertMode::Discretized;
  const octomap::point3d origin(static_cast<float>(s.origin.x()), static_cast<float>(s.origin.y()),
                                static_cast<float>(s.origin.z()));
  VoxelGrid grid(roomGrid(res));
  BaselineGrid base(roomGrid(res));
  std::vector<double> ours, theirs, theirs_disc, before;
  // One thread: the thread's CPU time (the shared machine's load does not enter); several: wall time.
  struct Clock {
    bool cpu;
    double now() const {
      timespec ts{};
      clock_gettime(cpu ? CLOCK_THREAD_CPUTIME_ID : CLOCK_MONOTONIC, &ts);
      return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
    }
  } clock{opts.threads == 1};
  ScanInsertResult r;
  for (auto _ : state) {
    grid.clear();
    const double t0 = clock.now();
    r = grid.insertScan(s.cloud, s.origin, opts);
    const double t1 = clock.now();
    benchmark::DoNotOptimize(r);
    auto tree = std::make_unique<octomap::OcTree>(res);
    const double t2 = clock.now();
    tree->insertPointCloud(s.octo, origin);
    const double t3 = clock.now();
    base.clear();
    const double t4 = clock.now();
    benchmark::DoNotOptimize(base.insert(s.cloud, s.origin));
    const double t5 = clock.now();
    if (discretized) {
      auto tree_d = std::make_unique<octomap::OcTree>(res);
      const double t6 = clock.now();
      tree_d->insertPointCloud(s.octo, origin, -1.0, false, true);
      const double t7 = clock.now();
      theirs_disc.push_back(t7 - t6);
    }
    ours.push_back(t1 - t0);
    theirs.push_back(t3 - t2);
    before.push_back(t5 - t4);
    state.SetIterationTime(ours.back());
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  auto minimum = [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); };
  state.SetLabel(std::string("kernel=") + toString(r.kernel) + (discretized ? " discretized" : " exact"));
  state.counters["rays"] = static_cast<double>(r.rays);
  state.counters["covered"] = static_cast<double>(r.covered);
  {  // the map against walking every beam (the chunk pass, two threads): voxels whose log-odds differ
    VoxelGrid walked(roomGrid(res));
    ScanInsertOptions all = opts;
    all.threads = 2;
    walked.insertScan(s.cloud, s.origin, all);
    std::size_t differ = 0;
    for (int k = 0; k < grid.dims().z(); ++k)
      for (int j = 0; j < grid.dims().y(); ++j)
        for (int i = 0; i < grid.dims().x(); ++i) differ += grid.logOdds({i, j, k}) != walked.logOdds({i, j, k});
    state.counters["voxels_differ_vs_walks"] = static_cast<double>(differ);
  }
  state.counters["octomap_ms"] = 1e3 * median(theirs);
  state.counters["speedup_median"] = median(theirs) / median(ours);
  state.counters["speedup_min"] = minimum(theirs) / minimum(ours);
  state.counters["baseline_ms"] = 1e3 * median(before);
  state.counters["vs_baseline_median"] = median(before) / median(ours);
  state.counters["vs_baseline_min"] = minimum(before) / minimum(ours);
  if (discretized) {
    state.counters["octomap_disc_ms"] = 1e3 * median(theirs_disc);
    state.counters["vs_octomap_disc_median"] = median(theirs_disc) / median(ours);
  }
}

}  // namespace

BENCHMARK(BM_VoxelInsert)
    ->ArgNames({"cm", "threads", "kernel", "mode"})
    ->ArgsProduct({{5, 10}, {1}, {1, 2, 3}, {0}})
    ->Args({5, 1, 0, 1})
    ->Args({10, 1, 0, 1})
    ->Args({5, 2, 0, 0})
    ->Args({10, 2, 0, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_OctomapInsert)->Arg(5)->Arg(10)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_VoxelVsOctomap)
    ->ArgNames({"cm", "threads", "mode", "kernel"})
    ->ArgsProduct({{5, 10}, {1}, {0, 1}, {0, 2}})
    ->Args({5, 1, 0, 1})
    ->Args({10, 1, 0, 1})
    ->Args({5, 2, 0, 0})
    ->Args({10, 2, 0, 0})
    ->Iterations(9)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
