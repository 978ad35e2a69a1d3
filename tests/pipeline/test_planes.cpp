// filters.planes on a simulated calibration-room image (2 mm noise), matched to the simulator's
// truth labels: the organized path (normals + organized multi-plane segmentation) and the RANSAC
// path both find the big surfaces with the right normals, deterministically.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "camera/ConversionTable.hpp"
#include "camera/ModelConfig.hpp"
#include "core/Geometry.hpp"
#include "sim/Scene.hpp"
#include "sim/Simulator.hpp"
#include "tests/pipeline/PipelineTestUtil.hpp"

namespace rangenav {
namespace {

struct Room {
  PipelineData data;
  SimResult sim;
  std::map<std::uint32_t, Plane> truth;
};

const Room& room() {
  static const Room r = [] {
    Room x;
    const ScannerParams p = profile("perceptron5000-paper");
    const ScannerModel m(p);
    const Scene scene = loadScene("calibration-room");
    SimOptions o;
    o.noise_m = 0.002;
    o.seed = 5;
    x.sim = simulate(scene, m, o);
    x.data.image = x.sim.image;
    x.data.model = p;
    x.data.cloud = ConversionTable(m).convert(x.sim.image);
    for (const auto& [label, plane] : scene.planarSurfacesInSensorFrame()) x.truth[label] = plane;
    return x;
  }();
  return r;
}

void checkAgainstTruth(const DataPtr& out, std::size_t min_surface) {
  const Room& r = room();
  std::map<std::uint32_t, std::size_t> label_pixels;
  for (std::size_t i = 0; i < r.sim.truth_label.size(); ++i)
    if (r.data.image->valid[i]) ++label_pixels[r.sim.truth_label[i]];
  // Each extracted plane belongs to the surface holding most of its pixels (purity > 95%), has
  // that surface's normal, and the planes of a surface cover most of it (organized segmentation
  // may split a wall that a box occludes into several connected regions).
  std::map<std::uint32_t, std::size_t> covered;
  for (const auto& e : out->planes) {
    std::map<std::uint32_t, std::size_t> votes;
    for (const auto i : e.indices) ++votes[r.sim.truth_label[i]];
    const auto best = std::max_element(votes.begin(), votes.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
    covered[best->first] += best->second;
    // RANSAC on an unorganized cloud may merge a small surface with a nearly coplanar neighbour:
    // check the planes of the big surfaces only.
    if (label_pixels[best->first] < min_surface) continue;
    SCOPED_TRACE("plane of " + std::to_string(e.indices.size()) + " pixels, mostly surface " + std::to_string(best->first));
    EXPECT_GT(best->second, 0.95 * static_cast<double>(e.indices.size()));
    ASSERT_TRUE(r.truth.count(best->first));
    EXPECT_LT(rad2deg(segcompAngle(e.plane.normal, r.truth.at(best->first).normal)), 1.0);
    EXPECT_LT(e.stats.rms_m, 0.01);
  }
  std::size_t matched = 0;
  for (const auto& [label, n] : label_pixels) {
    if (label == 0 || n < min_surface || !r.truth.count(label)) continue;
    SCOPED_TRACE("surface " + std::to_string(label) + " with " + std::to_string(n) + " pixels");
    EXPECT_GT(static_cast<double>(covered[label]), 0.75 * static_cast<double>(n));
    ++matched;
  }
  EXPECT_GE(matched, 4u);
  const auto& table = out->results["filters.planes"];
  EXPECT_EQ(table["planes"].size(), out->planes.size());
  EXPECT_EQ(table["angles"].size(), out->planes.size() * (out->planes.size() - 1) / 2);
}

TEST(Planes, OrganizedCloudsUseMultiPlaneSegmentationAndMatchTruth) {
  auto s = test::configuredStage("filters.planes", "");
  const DataPtr out = test::runStage(*s, room().data);
  EXPECT_EQ(out->results["filters.planes"]["method"], "organized");
  checkAgainstTruth(out, 8000);
  const DataPtr again = test::runStage(*s, room().data);
  ASSERT_EQ(again->planes.size(), out->planes.size());
  for (std::size_t k = 0; k < out->planes.size(); ++k) EXPECT_EQ(again->planes[k].indices, out->planes[k].indices);
}

TEST(Planes, UnorganizedCloudsUseSeededRansacDeterministically) {
  PipelineData flat = room().data;
  flat.cloud.mutate().rows = 1;
  flat.cloud.mutate().cols = static_cast<int>(flat.cloud->points.size());
  auto s = test::configuredStage("filters.planes", "{seed: 3}");
  const DataPtr a = test::runStage(*s, flat);
  EXPECT_EQ(a->results["filters.planes"]["method"], "ransac");
  checkAgainstTruth(a, 8000);
  const DataPtr b = test::runStage(*s, flat);
  ASSERT_EQ(a->planes.size(), b->planes.size());
  for (std::size_t k = 0; k < a->planes.size(); ++k) EXPECT_EQ(a->planes[k].indices, b->planes[k].indices);
  // method organized on an unorganized cloud is an error, not a silent fallback.
  auto o = test::configuredStage("filters.planes", "{method: organized}");
  EXPECT_THROW(test::runStage(*o, flat), InputError);
}

}  // namespace
}  // namespace rangenav
