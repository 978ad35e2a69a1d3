// The example pipelines in configs/pipelines/, each run on seeded synthetic data.
#include <gtest/gtest.h>

#include "camera/ModelConfig.hpp"
#include "io/CloudIO.hpp"
#include "io/RangeIO.hpp"
#include "sim/Scene.hpp"
#include "sim/Simulator.hpp"
#include "tests/pipeline/PipelineTestUtil.hpp"

namespace rangenav {
namespace {

const std::string kExamples = std::string(RANGENAV_SOURCE_DIR) + "/configs/pipelines/";

TEST(Examples, RangeImageMedianProjectPlanesSummary) {
  const std::string dir = test::tmpDir("ex_range");
  SimOptions o;
  o.noise_m = 0.002;
  o.seed = 2;
  const SimResult sim = simulate(loadScene("calibration-room"), ScannerModel(profile("perceptron5000-paper")), o);
  writeRangeImage(dir + "/room.range", sim.image);
  const RunResult r = runPipeline(loadPipeline(kExamples + "range-planes.yaml"), RunOptions{dir + "/room.range", dir + "/out"});
  ASSERT_EQ(r.outputs.size(), 2u);
  const OrganizedCloud cloud = readCloudPcd(dir + "/out/room.pcd");
  EXPECT_EQ(cloud.rows, 512);
  EXPECT_EQ(cloud.cols, 512);
  const auto j = nlohmann::json::parse(test::slurp(dir + "/out/room.summary.json"));
  ASSERT_EQ(j["stages"].size(), 7u);
  for (const auto& s : j["stages"]) EXPECT_GE(s["seconds"].get<double>(), 0.0);
  const auto& planes = j["results"]["planes"]["planes"];
  EXPECT_GE(planes.size(), 5u);  // floor, three walls and box faces
  for (const auto& p : planes) EXPECT_LT(p["rms_m"].get<double>(), 0.01);
  EXPECT_EQ(j["results"]["gate"]["wrap_suspect_pixels"].get<std::size_t>(), 0u);
}

TEST(Examples, RangeImagePlanesSummaryAndSnapshots) {
  const std::string dir = test::tmpDir("ex_snap");
  SimOptions o;
  o.noise_m = 0.002;
  const SimResult sim = simulate(loadScene("calibration-room"), ScannerModel(profile("perceptron5000-paper")), o);
  writeRangeImage(dir + "/room.range", sim.image);
  const RunResult r =
      runPipeline(loadPipeline(kExamples + "range-planes-snapshot.yaml"), RunOptions{dir + "/room.range", dir + "/out"});
  ASSERT_EQ(r.outputs.size(), 3u);
  for (const char* f : {"/out/room.planes.png", "/out/room.residual.png"}) {
    const std::string png = test::slurp(dir + f);
    ASSERT_GT(png.size(), 24u) << f;
    EXPECT_EQ(png.compare(1, 3, "PNG"), 0) << f;
    // IHDR: width and height, big-endian, at bytes 16 and 20.
    auto be32 = [&](std::size_t at) {
      return (int(std::uint8_t(png[at])) << 24) | (int(std::uint8_t(png[at + 1])) << 16) |
             (int(std::uint8_t(png[at + 2])) << 8) | int(std::uint8_t(png[at + 3]));
    };
    EXPECT_EQ(be32(16), 800) << f;
    EXPECT_EQ(be32(20), 600) << f;
  }
}

TEST(Examples, PcdVoxelOutliersPcd) {
  const std::string dir = test::tmpDir("ex_pcd");
  const SimResult sim = simulate(loadScene("calibration-room"), ScannerModel(profile("perceptron5000-paper")), SimOptions{});
  writeCloudPcd(dir + "/room_truth.pcd", sim.truth_xyz);
  const RunResult r = runPipeline(loadPipeline(kExamples + "pcd-voxel-outliers.yaml", {"voxel.leaf_m=0.1"}),
                                  RunOptions{dir + "/room_truth.pcd", dir});
  ASSERT_EQ(r.outputs.size(), 2u);
  const OrganizedCloud out = readCloudPcd(dir + "/room_truth_clean.pcd");
  EXPECT_EQ(out.rows, 1);
  EXPECT_GT(out.size(), 100u);
  EXPECT_LT(out.size(), sim.truth_xyz.validCount() / 10);
  const auto j = nlohmann::json::parse(test::slurp(dir + "/room_truth_clean.summary.json"));
  EXPECT_EQ(j["results"]["voxel"]["voxels"].get<std::size_t>() - j["results"]["outliers"]["removed_points"].get<std::size_t>(),
            out.size());
}

}  // namespace
}  // namespace rangenav
