// Whole-image conversion: lookup tables vs direct per-pixel model evaluation vs a plain copy of a
// buffer the size of the output (the memory-bandwidth floor). 512 x 512, single thread.
#include <benchmark/benchmark.h>

#include <cstring>
#include <random>

#include "camera/ConversionTable.hpp"
#include "camera/ModelConfig.hpp"
#include "core/Memory.hpp"

using namespace rangenav;

namespace {
RangeImage makeImage(const ScannerParams& p) {
  RangeImage img(p.rows, p.cols);
  img.intensity.assign(img.size(), 0.0);
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> ur(1, 4095);
  for (std::size_t i = 0; i < img.size(); ++i) {
    img.range[i] = ur(rng);
    img.valid[i] = (i % 50) != 0;
    img.intensity[i] = ur(rng) % 256;
  }
  return img;
}
}  // namespace

static void convertLut(benchmark::State& state, ConvertKernel kernel) {
  if (!convertKernelSupported(kernel)) {
    state.SkipWithError("kernel not supported on this CPU");
    return;
  }
  const ScannerModel model(profile("perceptron5000-paper"));
  const ConversionTable lut(model);
  const RangeImage img = makeImage(model.params());
  OrganizedCloud cloud;
  lut.convert(img, cloud, kernel);
  for (auto _ : state) {
    lut.convert(img, cloud, kernel);
    benchmark::DoNotOptimize(cloud.points.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(img.size()));
}

/// The lookup-table path as users get it (widest kernel the CPU supports).
static void BM_ConvertLut(benchmark::State& state) {
  // The kernel Auto resolves to (ConversionTable: AVX2+FMA, else SSE2, else scalar).
  state.SetLabel(convertKernelSupported(ConvertKernel::Avx2)   ? "auto=avx2"
                 : convertKernelSupported(ConvertKernel::Sse2) ? "auto=sse2"
                                                               : "auto=scalar");
  convertLut(state, ConvertKernel::Auto);
}
BENCHMARK(BM_ConvertLut)->Unit(benchmark::kMicrosecond);
/// The same tables through each fixed kernel, to see what the SIMD buys.
static void BM_ConvertLutKernel(benchmark::State& state) {
  const ConvertKernel k = static_cast<ConvertKernel>(state.range(0));
  state.SetLabel(toString(k));
  convertLut(state, k);
}
BENCHMARK(BM_ConvertLutKernel)
    ->Arg(static_cast<int>(ConvertKernel::Scalar))
    ->Arg(static_cast<int>(ConvertKernel::Sse2))
    ->Arg(static_cast<int>(ConvertKernel::Avx2))
    ->Unit(benchmark::kMicrosecond);

static void BM_ConvertNaive(benchmark::State& state) {
  state.SetLabel("scalar");
  const ScannerModel model(profile("perceptron5000-paper"));
  const RangeImage img = makeImage(model.params());
  OrganizedCloud cloud;
  convertDirect(model, img, cloud);
  for (auto _ : state) {
    convertDirect(model, img, cloud);
    benchmark::DoNotOptimize(cloud.points.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(img.size()));
}
BENCHMARK(BM_ConvertNaive)->Unit(benchmark::kMicrosecond);

static void BM_CopyOutput(benchmark::State& state) {
  state.SetLabel("memcpy");
  const std::size_t n = 512 * 512;
  std::vector<CloudPoint> src(n, CloudPoint{1.f, 2.f, 3.f, 4.f}), dst(n);
  for (auto _ : state) {
    std::memcpy(dst.data(), src.data(), n * sizeof(CloudPoint));
    benchmark::DoNotOptimize(dst.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(n));
}
BENCHMARK(BM_CopyOutput)->Unit(benchmark::kMicrosecond);

// BENCHMARK_MAIN with the program's allocator policy, so that in-process pipelines and frames
// allocate as `rangenav` does.
int main(int argc, char** argv) {
  rangenav::reuseLargeAllocations();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
