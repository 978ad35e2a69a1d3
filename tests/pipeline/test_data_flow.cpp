// The data flow between stages: what a stage does not change is handed on without a copy (the
// same image, cloud and plane buffers), a model is parsed once per pipeline instance (at
// configure), and filters.project takes its lookup table from the per-process cache.
#include <gtest/gtest.h>

#include <cstdio>

#include "camera/ConversionTable.hpp"
#include "camera/ModelConfig.hpp"
#include "io/RangeIO.hpp"
#include "sim/Scene.hpp"
#include "sim/Simulator.hpp"
#include "tests/pipeline/PipelineTestUtil.hpp"

namespace rangenav {
namespace {

ScannerParams smallCamera() {
  ScannerParams p = profile("perceptron5000-paper");
  p.rows = 96;
  p.cols = 128;
  p.nod_angle_rad = 0.78;  // a geometry no other test uses, so the cache counts below are ours
  return p;
}

PipelineData imageData(const ScannerParams& p) {
  PipelineData d;
  d.source = "room";
  d.image = simulate(loadScene("calibration-room"), ScannerModel(p), SimOptions{}).image;
  d.model = p;
  return d;
}

TEST(DataFlow, StagesShareWhatTheyDoNotChange) {
  const ScannerParams p = smallCamera();
  const PipelineData in = imageData(p);
  auto project = test::configuredStage("filters.project", "");
  const DataPtr projected = test::runStage(*project, in);
  ASSERT_TRUE(projected->cloud);
  EXPECT_TRUE(projected->image.sharesWith(in.image));  // project reads the image, keeps it

  const std::string dir = test::tmpDir("dataflow");
  auto writer = test::configuredStage("writers.pcd", "{filename: '" + dir + "/x.pcd'}");
  const DataPtr written = test::runStage(*writer, *projected);
  EXPECT_TRUE(written->cloud.sharesWith(projected->cloud));
  EXPECT_TRUE(written->image.sharesWith(in.image));

  auto planes = test::configuredStage("filters.planes", "{min_points: 300}");
  const DataPtr found = test::runStage(*planes, *projected);
  ASSERT_FALSE(found->planes.empty());
  EXPECT_TRUE(found->cloud.sharesWith(projected->cloud));
  auto summary = test::configuredStage("writers.summary", "{filename: '" + dir + "/x.summary.json'}");
  const DataPtr summarized = test::runStage(*summary, *found);
  EXPECT_TRUE(summarized->planes.sharesWith(found->planes));

  // A stage that changes the image makes a new one and drops the cloud; its input is untouched.
  auto median = test::configuredStage("filters.median", "{k: 3}");
  const DataPtr filtered = test::runStage(*median, *projected);
  EXPECT_FALSE(filtered->image.sharesWith(in.image));
  EXPECT_FALSE(filtered->cloud);
  EXPECT_TRUE(projected->cloud);
  EXPECT_EQ(projected->image->range, in.image->range);
}

TEST(DataFlow, ProjectBuildsOneTablePerModelAndSharesIt) {
  const ScannerParams p = smallCamera();
  const PipelineData in = imageData(p);
  const TableCacheStats before = tableCacheStats();
  auto a = test::configuredStage("filters.project", "");
  auto b = test::configuredStage("filters.project", "");  // another pipeline instance, same model
  const DataPtr x = test::runStage(*a, in), y = test::runStage(*a, in), z = test::runStage(*b, in);
  const TableCacheStats after = tableCacheStats();
  ASSERT_TRUE(x->table);
  EXPECT_EQ(x->table.get(), y->table.get());
  EXPECT_EQ(x->table.get(), z->table.get());
  EXPECT_LE(after.builds - before.builds, 1u);  // 0 if an earlier test of this process built it
  EXPECT_GE(after.hits - before.hits, 2u);
  // The cloud is the table's conversion of the image, exactly.
  const OrganizedCloud want = ConversionTable(ScannerModel(p)).convert(*in.image);
  ASSERT_EQ(z->cloud->size(), want.size());
  ASSERT_GT(want.validCount(), want.size() / 2);
  for (std::size_t i = 0; i < want.size(); i += 7) {
    EXPECT_EQ(z->cloud->points[i].x, want.points[i].x);
    EXPECT_EQ(z->cloud->points[i].z, want.points[i].z);
  }
  // Occupancy reads its exit points from the same table instead of building anything.
  auto occ = test::configuredStage("mapping.occupancy",
                                   "{resolution_m: 0.2, min_m: [-3, -3, -1], max_m: [3, 3, 6], z_min_m: 0.0, z_max_m: 1.0, "
                                   "require_floor: false}");
  const TableCacheStats mid = tableCacheStats();
  const DataPtr o = test::runStage(*occ, *x);
  EXPECT_EQ(o->results["mapping.occupancy"]["beam_origins"], "exit_points");
  EXPECT_EQ(tableCacheStats().builds, mid.builds);
  EXPECT_EQ(tableCacheStats().hits, mid.hits);  // d.table was used directly
}

TEST(DataFlow, AModelFileIsParsedOnceAtConfigure) {
  // The model file is read when the pipeline is configured; the images that follow use what was
  // parsed then, even when the file changes or goes away.
  const std::string dir = test::tmpDir("modelonce");
  ScannerParams p = smallCamera();
  p.standoff_units = 250.0;
  saveModelFile(p, dir + "/cam.yaml");
  RangeImage img(p.rows, p.cols);
  for (std::size_t i = 0; i < img.size(); ++i) {
    img.range[i] = 1000.0 + static_cast<double>(i % 50);
    img.valid[i] = 1;
  }
  writeRangeImage(dir + "/scan.range", img);
  auto reader = test::configuredStage("readers.range", "{filename: '" + dir + "/scan.range', model: '" + dir + "/cam.yaml'}");
  auto project = test::configuredStage("filters.project", "{model: '" + dir + "/cam.yaml'}");
  ASSERT_EQ(std::remove((dir + "/cam.yaml").c_str()), 0);
  const DataPtr read = test::runStage(*reader, PipelineData{});
  ASSERT_TRUE(read->model);
  EXPECT_EQ(read->model->standoff_units, 250.0);
  const DataPtr cloud = test::runStage(*project, *read);
  EXPECT_EQ(cloud->model->standoff_units, 250.0);
  EXPECT_EQ(cloud->cloud->validCount(), img.size());
  // The centre pixel's z is (r + r0) * delta with the parsed r0 (not the profile's).
  const std::size_t c = static_cast<std::size_t>(p.rows / 2) * p.cols + p.cols / 2;
  const Eigen::Vector3d want = ScannerModel(p).toPoint(p.rows / 2, p.cols / 2, img.range[c]);
  EXPECT_NEAR(cloud->cloud->points[c].z, want.z(), 1e-5);
}

TEST(DataFlow, StageTimingsCountThePointsOfEachStagesOutput) {
  // runPipeline reuses a stage's input count when the stage hands the same buffer on; every
  // count must still be that of the stage's own output, computed here stage by stage.
  const std::string dir = test::tmpDir("counts");
  const ScannerParams p = smallCamera();
  saveModelFile(p, dir + "/cam.yaml");
  RangeImage img = *imageData(p).image;
  for (std::size_t i = 0; i < img.size(); i += 7) img.valid[i] = 0;  // holes
  writeRangeImage(dir + "/scan.range", img);
  const std::vector<std::pair<std::string, std::string>> stages = {
      {"readers.range", "{filename: '" + dir + "/scan.range', model: '" + dir + "/cam.yaml'}"},
      {"filters.range_gate", "{max_range_m: 6.0, wrap_window: 0}"},
      {"filters.project", "{}"},
      {"writers.pcd", "{filename: '" + dir + "/ref.pcd'}"},
      {"filters.crop", "{min_m: [-2, -2, 0], max_m: [2, 2, 4.5]}"},
      {"writers.pcd", "{filename: '" + dir + "/ref2.pcd'}"}};
  std::string yaml;
  for (const auto& [type, params] : stages) yaml += "- {type: " + type + ", params: " + params + "}\n";
  test::writeText(dir + "/p.yaml", yaml);
  const RunResult r = runPipeline(loadPipeline(dir + "/p.yaml"), RunOptions{"", dir + "/out"});
  ASSERT_EQ(r.stages.size(), stages.size());

  PipelineData d;
  std::size_t previous = 0;
  for (std::size_t i = 0; i < stages.size(); ++i) {
    auto stage = test::configuredStage(stages[i].first, stages[i].second);
    const DataPtr out = test::runStage(*stage, d);
    const std::size_t want = out->cloud ? out->cloud->validCount() : out->image->validCount();
    EXPECT_EQ(r.stages[i].points_in, previous) << stages[i].first;
    EXPECT_EQ(r.stages[i].points_out, want) << stages[i].first;
    previous = want;
    d = *out;
  }
  // The counts changed where a stage changed the data, so both ways of counting were exercised.
  EXPECT_LT(r.stages[1].points_out, r.stages[0].points_out);  // the gate dropped pixels
  EXPECT_LT(r.stages[4].points_out, r.stages[3].points_out);  // the crop dropped points
  EXPECT_EQ(r.stages[3].points_out, r.stages[2].points_out);  // the writer handed the cloud on
  EXPECT_GT(r.stages[5].points_out, 0u);
}

}  // namespace
}  // namespace rangenav
