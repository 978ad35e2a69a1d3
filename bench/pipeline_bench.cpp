// The README's range-planes pipeline (configs/pipelines/range-planes.yaml) on one 512 x 512 image
// of the simulator's calibration room (2 mm noise, seed 1), in process, PCD written
// (binary_compressed): the whole run, each of its stages as timed inside that run, and the
// stage kernels alone on the same data, each kernel (scalar / SSE2 / AVX2) side by side.
// One thread. The label says which kernels ran.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "camera/ConversionTable.hpp"
#include "camera/ModelConfig.hpp"
#include "filters/OrganizedPlanes.hpp"
#include "filters/RangeFilters.hpp"
#include "io/CloudIO.hpp"
#include "io/RangeIO.hpp"
#include "pipeline/Pipeline.hpp"
#include "sim/Scene.hpp"
#include "sim/Simulator.hpp"

using namespace rangenav;

namespace {

/// The input image, its file and an output directory, made once per process.
struct Scan {
  std::string dir, input;
  RangeImage image;
  ScannerParams params;
};

const Scan& scan() {
  static const Scan s = [] {
    Scan s;
    s.dir = (std::filesystem::temp_directory_path() / ("rangenav-bench-pipeline-" + std::to_string(::getpid()))).string();
    std::filesystem::create_directories(s.dir + "/out");
    s.params = profile("perceptron5000-paper");
    const Simulator sim{ScannerModel(s.params)};
    SimOptions so;
    so.noise_m = 0.002;
    so.seed = 1;
    s.image = sim.run(loadScene("calibration-room"), so).image;
    s.input = s.dir + "/room.range";
    writeRangeImage(s.input, s.image);
    return s;
  }();
  return s;
}

/// Removes the scratch directory when the benchmark binary exits.
struct ScratchCleanup {
  ~ScratchCleanup() {
    std::error_code ec;
    std::filesystem::path d = std::filesystem::temp_directory_path() / ("rangenav-bench-pipeline-" + std::to_string(::getpid()));
    std::filesystem::remove_all(d, ec);
  }
} cleanup;

const Pipeline& rangePlanes() {
  static const Pipeline p = loadPipeline(std::string(RANGENAV_SOURCE_DIR) + "/configs/pipelines/range-planes.yaml");
  return p;
}

RunResult runOnce() {
  RunOptions o;
  o.input = scan().input;
  o.out_dir = scan().dir + "/out";
  return runPipeline(rangePlanes(), o);
}

/// Which kernel each stage runs on this CPU.
std::string kernelLabel() {
  return std::string("median,range_gate:") + toString(resolveFilterKernel(FilterKernel::Auto)) +
         " project:" + (convertKernelSupported(ConvertKernel::Avx2) ? "avx2" : convertKernelSupported(ConvertKernel::Sse2) ? "sse2" : "scalar") +
         " planes:grid(" + std::string(resolveFilterKernel(FilterKernel::Auto) == FilterKernel::Avx2 ? "avx2" : "scalar") + ") pcd:lzf(scalar)";
}

void setKernelCounters(benchmark::State& state, FilterKernel k) {
  const FilterKernel used = resolveFilterKernel(k);
  state.counters["avx2"] = used == FilterKernel::Avx2 ? 1 : 0;
  state.counters["sse2"] = used == FilterKernel::Sse2 ? 1 : 0;
  state.counters["avx512"] = 0;  // no AVX-512 kernels in these stages
}

}  // namespace

/// The whole pipeline, as `rangenav run configs/pipelines/range-planes.yaml room.range` does it.
static void BM_PipelineRangePlanes(benchmark::State& state) {
  scan();
  runOnce();
  for (auto _ : state) benchmark::DoNotOptimize(runOnce());
  state.SetLabel(kernelLabel());
  setKernelCounters(state, FilterKernel::Auto);
}
BENCHMARK(BM_PipelineRangePlanes)->Unit(benchmark::kMillisecond)->UseRealTime();

/// One stage of that pipeline, timed by runPipeline inside each whole run (its process() call).
/// A fixed 20 runs each: the manual time is one stage's, so the default minimum time would take
/// thousands of whole runs for the short stages (writers.summary takes 0.01 ms of a 50-ms run).
static void BM_PipelineStage(benchmark::State& state, const std::string& tag) {
  scan();
  runOnce();
  for (auto _ : state) {
    const RunResult r = runOnce();
    double s = -1;
    for (const auto& t : r.stages)
      if (t.tag == tag) s = t.seconds;
    if (s < 0) {
      state.SkipWithError(("no stage tagged " + tag).c_str());
      return;
    }
    state.SetIterationTime(s);
  }
  state.SetLabel(kernelLabel());
  setKernelCounters(state, FilterKernel::Auto);
}
BENCHMARK_CAPTURE(BM_PipelineStage, readers_range, std::string("read"))->Iterations(20)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PipelineStage, filters_median, std::string("filters.median"))->Iterations(20)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PipelineStage, filters_range_gate, std::string("gate"))->Iterations(20)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PipelineStage, filters_project, std::string("project"))->Iterations(20)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PipelineStage, writers_pcd, std::string("cloud"))->Iterations(20)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PipelineStage, filters_planes, std::string("planes"))->Iterations(20)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PipelineStage, writers_summary, std::string("writers.summary"))->Iterations(20)->UseManualTime()->Unit(benchmark::kMillisecond);

// ---- the kernels alone -----------------------------------------------------------------------

/// filters.median's kernel (7 x 7) on the room image, per instruction set.
static void BM_MedianKernel(benchmark::State& state) {
  const FilterKernel k = static_cast<FilterKernel>(state.range(0));
  state.SetLabel(toString(k));
  if (!filterKernelSupported(k)) {
    state.SkipWithError("kernel not supported on this CPU");
    return;
  }
  const RangeImage& img = scan().image;
  RangeImage out;
  medianFilter(img, 7, out, k);
  for (auto _ : state) {
    medianFilter(img, 7, out, k);
    benchmark::DoNotOptimize(out.range.data());
  }
  setKernelCounters(state, k);
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(img.size()));
}
BENCHMARK(BM_MedianKernel)
    ->Arg(static_cast<int>(FilterKernel::Scalar))
    ->Arg(static_cast<int>(FilterKernel::Sse2))
    ->Arg(static_cast<int>(FilterKernel::Avx2))
    ->Unit(benchmark::kMillisecond);

/// filters.range_gate's kernel (gates + 7 x 7 wrap check) on the median-filtered room image.
static void BM_RangeGateKernel(benchmark::State& state) {
  const FilterKernel k = static_cast<FilterKernel>(state.range(0));
  state.SetLabel(toString(k));
  if (!filterKernelSupported(k)) {
    state.SkipWithError("kernel not supported on this CPU");
    return;
  }
  const RangeImage img = medianFilter(scan().image, 7);
  RangeGateOptions o;
  o.min_units = 0;
  o.max_units = scan().params.maxRangeUnits();
  o.wrap_jump_units = 2048;
  for (auto _ : state) benchmark::DoNotOptimize(rangeGate(img, o, k));
  setKernelCounters(state, k);
}
BENCHMARK(BM_RangeGateKernel)
    ->Arg(static_cast<int>(FilterKernel::Scalar))
    ->Arg(static_cast<int>(FilterKernel::Sse2))
    ->Arg(static_cast<int>(FilterKernel::Avx2))
    ->Unit(benchmark::kMillisecond);

namespace {
OrganizedCloud roomCloud() {
  const ConversionTable lut{ScannerModel(scan().params)};
  return lut.convert(medianFilter(scan().image, 7));
}
}  // namespace

/// filters.planes' organized path on the room cloud: arg 0 the grid implementation that
/// filters.planes runs (extractPlanesOrganized) with the eigenvector kernel of arg 1 (1 scalar,
/// 3 AVX2; 0 Auto), arg 0 = 1 the reference through PCL's classes (the "before").
static void BM_PlanesOrganized(benchmark::State& state) {
  const OrganizedCloud cloud = roomCloud();
  OrganizedPlaneOptions o;
  const bool pcl = state.range(0) == 1;
  o.kernel = static_cast<FilterKernel>(state.range(1));
  if (!pcl && !filterKernelSupported(o.kernel)) {
    state.SkipWithError("kernel not supported on this CPU");
    return;
  }
  auto run = [&] { return pcl ? extractPlanesOrganizedPcl(cloud, o) : extractPlanesOrganized(cloud, o); };
  std::size_t planes = run().size();
  for (auto _ : state) benchmark::DoNotOptimize(planes = run().size());
  state.counters["planes"] = static_cast<double>(planes);
  const FilterKernel used = pcl ? FilterKernel::Scalar : resolveFilterKernel(o.kernel) == FilterKernel::Avx2 ? FilterKernel::Avx2 : FilterKernel::Scalar;
  state.SetLabel(pcl ? "pcl (reference), kernel=scalar" : std::string("grid, kernel=") + toString(used));
  setKernelCounters(state, used);
}
BENCHMARK(BM_PlanesOrganized)
    ->ArgNames({"pcl", "kernel"})
    ->Args({0, static_cast<int>(FilterKernel::Scalar)})
    ->Args({0, static_cast<int>(FilterKernel::Avx2)})
    ->Args({1, static_cast<int>(FilterKernel::Scalar)})
    ->Unit(benchmark::kMillisecond);

/// writers.pcd's binary_compressed encoding of the room cloud, to a file.
static void BM_PcdWriteCompressed(benchmark::State& state) {
  const OrganizedCloud cloud = roomCloud();
  const std::string path = scan().dir + "/bench.pcd";
  writeCloudPcd(path, cloud, PcdEncoding::BinaryCompressed);
  for (auto _ : state) writeCloudPcd(path, cloud, PcdEncoding::BinaryCompressed);
  state.counters["bytes"] = static_cast<double>(std::filesystem::file_size(path));
  state.SetLabel("lzf, scalar");
  setKernelCounters(state, FilterKernel::Scalar);
}
BENCHMARK(BM_PcdWriteCompressed)->Unit(benchmark::kMillisecond);
