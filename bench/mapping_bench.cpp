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

#include <memory>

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
/// default); range(2): 1 = AVX-512 walk where the CPU has it, 0 = scalar walk.
void BM_VoxelInsert(benchmark::State& state) {
  const Scene& s = scene();
  const double res = static_cast<double>(state.range(0)) / 100.0;
  ScanInsertOptions opts;
  opts.threads = static_cast<std::size_t>(state.range(1));
  detail::setVoxelWalkSimd(state.range(2) != 0);
  VoxelGrid grid(roomGrid(res));
  ScanInsertResult r;
  for (auto _ : state) {
    state.PauseTiming();
    grid.clear();
    state.ResumeTiming();
    r = grid.insertScan(s.cloud, s.origin, opts);
    benchmark::DoNotOptimize(r);
  }
  detail::setVoxelWalkSimd(true);
  state.counters["simd"] = detail::voxelWalkSimd() && state.range(2) != 0 ? 1 : 0;
  state.counters["rays"] = static_cast<double>(s.cloud.size());
  state.counters["voxel_visits"] = static_cast<double>(r.voxels_traversed);
  state.counters["rays_per_s"] = benchmark::Counter(static_cast<double>(s.cloud.size()),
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

}  // namespace

BENCHMARK(BM_VoxelInsert)
    ->ArgNames({"cm", "threads", "simd"})
    ->Args({5, 1, 1})
    ->Args({10, 1, 1})
    ->Args({5, 1, 0})
    ->Args({10, 1, 0})
    ->Args({5, 2, 1})
    ->Args({10, 2, 1})
    ->Args({5, 2, 0})
    ->Args({10, 2, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_OctomapInsert)->Arg(5)->Arg(10)->Unit(benchmark::kMillisecond)->UseRealTime();
