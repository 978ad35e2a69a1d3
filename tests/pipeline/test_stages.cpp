// Every stage: created by name, bad parameters rejected (unknown key, wrong type, out of range,
// each naming file:line, stage and key), and an exact answer on seeded synthetic data.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <tuple>

#include "camera/ModelConfig.hpp"
#include "camera/ScannerModel.hpp"
#include "filters/CloudFilters.hpp"
#include "io/CloudIO.hpp"
#include "io/RangeIO.hpp"
#include "sim/Scene.hpp"
#include "tests/pipeline/PipelineTestUtil.hpp"

namespace rangenav {
namespace {

using test::configError;
using test::configuredStage;
using test::runStage;

const float kNaN = std::numeric_limits<float>::quiet_NaN();

TEST(Stages, EveryRegisteredStageIsCreatedByName) {
  const std::vector<std::string> expected = {"readers.range",   "readers.pcd",      "filters.median",  "filters.range_gate",
                                             "filters.project", "filters.voxel",    "filters.outliers", "filters.crop",
                                             "filters.transform", "filters.planes", "writers.pcd",     "writers.summary",
                                             "mapping.occupancy", "planning.plan", "writers.grid", "writers.snapshot"};
  ASSERT_EQ(stageRegistry().size(), expected.size());
  for (const auto& type : expected) {
    auto s = createStage(type);
    ASSERT_TRUE(s) << type;
    EXPECT_EQ(s->info().type, type);
    EXPECT_FALSE(s->info().description.empty()) << type;
    ParamSet ps("s", "f");
    s->declare(ps);
    for (const auto& p : ps.specs()) EXPECT_FALSE(p.help.empty()) << type << "." << p.name;
  }
  EXPECT_THROW(createStage("filters.nonsense"), ConfigError);
}

TEST(Stages, BadParametersAreRejectedWithFileLineStageAndKey) {
  struct Case {
    std::string type, params, key, what;
  };
  const std::vector<Case> cases = {
      {"readers.range", "{filename: a.range, invalid_value: x}", "invalid_value", "a number or 'none'"},
      {"readers.range", "{filename: a.range, model: no-such-profile}", "model", "model file or profile"},
      {"readers.range", "{filename: a.range, bogus: 1}", "bogus", "unknown key"},
      {"readers.pcd", "{filename: [a, b]}", "filename", "expected a string"},
      {"filters.median", "{k: 4}", "k", "odd"},
      {"filters.median", "{k: seven}", "k", "an integer"},
      {"filters.median", "{k: 7.5}", "k", "an integer"},
      {"filters.median", "{size: 7}", "size", "unknown key"},
      {"filters.range_gate", "{wrap_window: 4}", "wrap_window", "odd"},
      {"filters.range_gate", "{wrap_fraction: 2}", "wrap_fraction", "(0, 1]"},
      {"filters.range_gate", "{min_range_m: 3, max_range_m: 2}", "max_range_m", ">= min_range_m"},
      {"filters.project", "{as: spherical}", "as", "mirror, orthogonal"},
      {"filters.voxel", "{leaf_m: 0}", "leaf_m", "> 0"},
      {"filters.voxel", "{leaf_m: [1, 2]}", "leaf_m", "a number"},
      {"filters.voxel", "{min_points: 0}", "min_points", ">= 1"},
      {"filters.outliers", "{mean_k: 0}", "mean_k", "[1, 1000]"},
      {"filters.outliers", "{stddev_mult: -1}", "stddev_mult", ">= 0"},
      {"filters.crop", "{min_m: [0, 0, 0]}", "max_m", "required"},
      {"filters.crop", "{min_m: [0, 0], max_m: [1, 1, 1]}", "min_m", "3 numbers"},
      {"filters.crop", "{min_m: [0, 0, 2], max_m: [1, 1, 1]}", "max_m", ">= min_m"},
      {"filters.crop", "{min_m: [0, 0, 0], max_m: [1, 1, 1], negative: maybe}", "negative", "true or false"},
      {"filters.transform", "{matrix: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1], rpy_deg: [0, 0, 1]}", "matrix", "not both"},
      {"filters.transform", "{matrix: [2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]}", "matrix", "rotation"},
      {"filters.transform", "{position_m: [1, 2, x]}", "position_m", "3 numbers"},
      {"filters.planes", "{method: magic}", "method", "auto, organized or ransac"},
      {"filters.planes", "{min_points: 2}", "min_points", ">= 3"},
      {"filters.planes", "{angular_threshold_deg: 95}", "angular_threshold_deg", "(0, 90)"},
      {"writers.pcd", "{encoding: zip}", "encoding", "ascii, binary or binary_compressed"},
      {"writers.summary", "{filename: ''}", "filename", "file name"},
      {"writers.snapshot", "{color: plaid}", "color", "height, intensity, label or residual"},
      {"writers.snapshot", "{view: under}", "view", "front, top, iso or sensor"},
      {"writers.snapshot", "{width: 3}", "width", "16 to 8192"},
  };
  for (const auto& c : cases) {
    const std::string msg = configError(c.type, c.params);
    SCOPED_TRACE(c.type + " " + c.params);
    ASSERT_FALSE(msg.empty());
    // A bad value names its own line; a missing required key names the stage's line.
    EXPECT_NE(msg.find(c.what == "required" ? "test.yaml:1" : "test.yaml:2"), std::string::npos) << msg;
    EXPECT_NE(msg.find("(" + c.type + ")"), std::string::npos) << msg;
    EXPECT_NE(msg.find("key '" + c.key + "'"), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.what), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

// ---- range-image stages -------------------------------------------------------------------------

RangeImage randomImage(int rows, int cols, unsigned seed, double invalid_share) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> r(1, 4095);
  std::uniform_real_distribution<double> u(0, 1);
  RangeImage img(rows, cols);
  for (std::size_t i = 0; i < img.size(); ++i) {
    img.range[i] = r(rng);
    img.valid[i] = u(rng) >= invalid_share;
    if (!img.valid[i]) img.range[i] = 0;
  }
  return img;
}

/// Brute-force k x k median over valid pixels, (n/2)-th smallest (pcl::MedianFilter's choice).
double bruteMedian(const RangeImage& img, int row, int col, int k) {
  std::vector<double> v;
  for (int r = row - k / 2; r <= row + k / 2; ++r)
    for (int c = col - k / 2; c <= col + k / 2; ++c)
      if (r >= 0 && c >= 0 && r < img.rows && c < img.cols && img.valid[img.index(r, c)]) v.push_back(img.range[img.index(r, c)]);
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

TEST(Stages, MedianEqualsBruteForceMedianIgnoringInvalidPixels) {
  const RangeImage img = randomImage(23, 31, 7, 0.3);
  for (const int k : {3, 7}) {
    auto s = configuredStage("filters.median", "{k: " + std::to_string(k) + "}");
    PipelineData d;
    d.image = img;
    const DataPtr out = runStage(*s, d);
    ASSERT_TRUE(out->image);
    for (int r = 0; r < img.rows; ++r)
      for (int c = 0; c < img.cols; ++c) {
        const std::size_t i = img.index(r, c);
        ASSERT_EQ(out->image->valid[i], img.valid[i]);
        if (img.valid[i]) ASSERT_EQ(out->image->range[i], bruteMedian(img, r, c, k)) << r << "," << c << " k=" << k;
        else ASSERT_EQ(out->image->range[i], 0.0);
      }
  }
}

TEST(Stages, RangeGateDropsOutOfRangeAndWrappedPixels) {
  // A smooth 40 x 40 surface around 3000 units; some pixels wrapped by -4096 (a far surface read as
  // near), a few below/above the metric gates.
  const ScannerParams p = profile("perceptron5000-paper");
  const ScannerModel m(p);
  RangeImage img(40, 40);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> noise(-20, 20);
  std::set<std::size_t> wrapped, low, high;
  for (std::size_t i = 0; i < img.size(); ++i) {
    img.range[i] = 3000 + noise(rng);
    img.valid[i] = 1;
  }
  for (std::size_t i = 13; i < img.size(); i += 97) {
    img.range[i] = 400 + noise(rng);  // a surface ~2600 units farther than the wrap point reads as near
    wrapped.insert(i);
  }
  const double min_m = m.pathLength(2000.0), max_m = m.pathLength(3015.5);
  for (std::size_t i = 0; i < img.size(); ++i) {
    if (wrapped.count(i)) continue;
    if (img.range[i] > 3015.5) high.insert(i);
  }
  // min gate at 2000 units: every wrapped pixel sits below it, so the min gate takes them first.
  auto s = configuredStage("filters.range_gate", "{model: perceptron5000-paper, min_range_m: " + std::to_string(min_m) +
                                                     ", max_range_m: " + std::to_string(max_m) + "}");
  PipelineData d;
  d.image = img;
  DataPtr out = runStage(*s, d);
  const auto& res = out->results["filters.range_gate"];
  EXPECT_EQ(res["below_min_pixels"].get<std::size_t>(), wrapped.size());
  EXPECT_EQ(res["above_max_pixels"].get<std::size_t>(), high.size());
  for (std::size_t i = 0; i < img.size(); ++i)
    ASSERT_EQ(out->image->valid[i] == 0, wrapped.count(i) || high.count(i)) << i;

  // Without metric gates the wrap-around check alone finds exactly the wrapped pixels.
  auto w = configuredStage("filters.range_gate", "{model: perceptron5000-paper}");
  out = runStage(*w, d);
  EXPECT_EQ(out->results["filters.range_gate"]["wrap_suspect_pixels"].get<std::size_t>(), wrapped.size());
  for (std::size_t i = 0; i < img.size(); ++i) ASSERT_EQ(out->image->valid[i] == 0, wrapped.count(i) > 0) << i;

  // No model anywhere: a clear error.
  auto nomodel = configuredStage("filters.range_gate", "");
  EXPECT_THROW(runStage(*nomodel, d), InputError);
}

TEST(Stages, ProjectMatchesTheModelPixelByPixel) {
  ScannerParams p = profile("perceptron5000-paper");
  p.rows = 12;
  p.cols = 16;
  const std::string dir = test::tmpDir("project");
  saveModelFile(p, dir + "/small.yaml");
  const RangeImage img = randomImage(12, 16, 5, 0.2);
  for (const std::string kind : {"mirror", "orthogonal", "azimuth-elevation"}) {
    auto s = configuredStage("filters.project", "{model: " + dir + "/small.yaml, as: " + kind + "}");
    PipelineData d;
    d.image = img;
    const DataPtr out = runStage(*s, d);
    ASSERT_TRUE(out->cloud);
    ASSERT_EQ(out->cloud->rows, 12);
    ASSERT_EQ(out->cloud->cols, 16);
    ScannerParams q = p;
    q.model = modelKindFromString(kind, "test");
    const ScannerModel m(q);
    for (int r = 0; r < 12; ++r)
      for (int c = 0; c < 16; ++c) {
        const CloudPoint& pt = out->cloud->points[img.index(r, c)];
        if (!img.valid[img.index(r, c)]) {
          EXPECT_TRUE(std::isnan(pt.x));
          continue;
        }
        const Eigen::Vector3d e = m.toPoint(r, c, img.range[img.index(r, c)]);
        EXPECT_NEAR(pt.x, e.x(), 1e-4);
        EXPECT_NEAR(pt.y, e.y(), 1e-4);
        EXPECT_NEAR(pt.z, e.z(), 1e-4);
      }
  }
  // Wrong image size for the model.
  auto s = configuredStage("filters.project", "{model: perceptron5000-paper}");
  PipelineData d;
  d.image = img;
  EXPECT_THROW(runStage(*s, d), InputError);
}

// ---- cloud stages -----------------------------------------------------------------------------

OrganizedCloud gridCloud(int rows, int cols, unsigned seed, double nan_share) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  std::uniform_real_distribution<double> s(0, 1);
  OrganizedCloud c;
  c.rows = rows;
  c.cols = cols;
  for (int i = 0; i < rows * cols; ++i) {
    if (s(rng) < nan_share) c.points.push_back(CloudPoint{kNaN, kNaN, kNaN, kNaN});
    else c.points.push_back(CloudPoint{u(rng), u(rng), u(rng), static_cast<float>(i % 50)});
  }
  return c;
}

TEST(Stages, CropKeepsExactlyThePointsInsideTheBoxAndTheGrid) {
  const OrganizedCloud c = gridCloud(20, 30, 11, 0.1);
  auto s = configuredStage("filters.crop", "{min_m: [-1, -0.5, -2], max_m: [1.5, 2, 0.25]}");
  PipelineData d;
  d.cloud = c;
  const DataPtr out = runStage(*s, d);
  ASSERT_EQ(out->cloud->rows, 20);
  ASSERT_EQ(out->cloud->cols, 30);
  std::size_t inside = 0;
  for (std::size_t i = 0; i < c.points.size(); ++i) {
    const CloudPoint& p = c.points[i];
    const bool in = std::isfinite(p.x) && p.x >= -1 && p.x <= 1.5f && p.y >= -0.5f && p.y <= 2 && p.z >= -2 && p.z <= 0.25f;
    inside += in;
    if (in) {
      EXPECT_EQ(out->cloud->points[i].x, p.x);
      EXPECT_EQ(out->cloud->points[i].intensity, p.intensity);
    } else {
      EXPECT_TRUE(std::isnan(out->cloud->points[i].x)) << i;
    }
  }
  EXPECT_EQ(out->cloud->validCount(), inside);
  EXPECT_EQ(out->results["filters.crop"]["kept_points"].get<std::size_t>(), inside);

  // Unorganized input: the kept points compacted in input order; negative keeps the rest.
  OrganizedCloud flat = c;
  flat.rows = 1;
  flat.cols = static_cast<int>(flat.points.size());
  auto neg = configuredStage("filters.crop", "{min_m: [-1, -0.5, -2], max_m: [1.5, 2, 0.25], negative: true}");
  d.cloud = flat;
  const DataPtr o2 = runStage(*neg, d);
  EXPECT_EQ(o2->cloud->rows, 1);
  EXPECT_EQ(o2->cloud->size(), flat.validCount() - inside);
}

TEST(Stages, TransformAppliesTWorldSensorExactly) {
  const OrganizedCloud c = gridCloud(5, 7, 2, 0.2);
  const Eigen::Matrix3d R = rotationFromRpy(deg2rad(10), deg2rad(-20), deg2rad(30));
  const Eigen::Vector3d t(1, -2, 0.5);
  auto check = [&](const DataPtr& out) {
    ASSERT_EQ(out->cloud->rows, 5);
    EXPECT_EQ(out->frame, "world");
    for (std::size_t i = 0; i < c.points.size(); ++i) {
      const CloudPoint& p = c.points[i];
      const CloudPoint& q = out->cloud->points[i];
      if (!std::isfinite(p.x)) {
        EXPECT_TRUE(std::isnan(q.x));
        continue;
      }
      const Eigen::Vector3d e = R * Eigen::Vector3d(p.x, p.y, p.z) + t;
      EXPECT_NEAR(q.x, e.x(), 1e-6);
      EXPECT_NEAR(q.y, e.y(), 1e-6);
      EXPECT_NEAR(q.z, e.z(), 1e-6);
      EXPECT_EQ(q.intensity, p.intensity);
    }
  };
  PipelineData d;
  d.cloud = c;
  check(runStage(*configuredStage("filters.transform", "{position_m: [1, -2, 0.5], rpy_deg: [10, -20, 30]}"), d));
  std::string m = "[";
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k) {
      const double v = r < 3 ? (k < 3 ? R(r, k) : t(r)) : (k == 3 ? 1.0 : 0.0);
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.17g", v);
      m += std::string(r || k ? ", " : "") + buf;
    }
  m += "]";
  check(runStage(*configuredStage("filters.transform", "{matrix: " + m + "}"), d));
  const std::string dir = test::tmpDir("pose");
  test::writeText(dir + "/pose.yaml", "position_m: [1, -2, 0.5]\nrpy_deg: [10, -20, 30]\n");
  check(runStage(*configuredStage("filters.transform", "{pose_file: " + dir + "/pose.yaml}"), d));
  test::writeText(dir + "/bad.yaml", "position_m: [1, -2, 0.5]\nyaw: 3\n");
  const std::string err = configError("filters.transform", "{pose_file: " + dir + "/bad.yaml}");
  EXPECT_NE(err.find("bad.yaml:2"), std::string::npos) << err;
  EXPECT_NE(err.find("yaw"), std::string::npos) << err;
}

/// Brute-force voxel centroids, keyed by floor(p * (1/leaf)) in float as PCL computes it.
std::map<std::tuple<long, long, long>, Eigen::Vector4d> bruteVoxels(const OrganizedCloud& c, float leaf) {
  const float inv = 1.0f / leaf;
  std::map<std::tuple<long, long, long>, std::pair<Eigen::Vector4d, int>> acc;
  for (const auto& p : c.points) {
    if (!std::isfinite(p.x)) continue;
    const auto key = std::make_tuple(static_cast<long>(std::floor(p.x * inv)), static_cast<long>(std::floor(p.y * inv)),
                                     static_cast<long>(std::floor(p.z * inv)));
    auto& a = acc.emplace(key, std::make_pair(Eigen::Vector4d::Zero().eval(), 0)).first->second;
    a.first += Eigen::Vector4d(p.x, p.y, p.z, p.intensity);
    ++a.second;
  }
  std::map<std::tuple<long, long, long>, Eigen::Vector4d> out;
  for (const auto& [k, a] : acc) out[k] = a.first / a.second;
  return out;
}

void expectVoxelsEqual(const OrganizedCloud& got, const OrganizedCloud& in, float leaf) {
  const auto want = bruteVoxels(in, leaf);
  ASSERT_EQ(got.size(), want.size());
  // Match each output point to the brute-force centroid of the voxel it falls in.
  std::set<std::tuple<long, long, long>> seen;
  const float inv = 1.0f / leaf;
  for (const auto& p : got.points) {
    const auto key = std::make_tuple(static_cast<long>(std::floor(p.x * inv)), static_cast<long>(std::floor(p.y * inv)),
                                     static_cast<long>(std::floor(p.z * inv)));
    const auto it = want.find(key);
    ASSERT_NE(it, want.end());
    EXPECT_TRUE(seen.insert(key).second) << "voxel twice";
    const double tol = 1e-5 * std::max(1.0, it->second.head<3>().cwiseAbs().maxCoeff());
    EXPECT_NEAR(p.x, it->second[0], tol);
    EXPECT_NEAR(p.y, it->second[1], tol);
    EXPECT_NEAR(p.z, it->second[2], tol);
    EXPECT_NEAR(p.intensity, it->second[3], 1e-3);
  }
}

TEST(Stages, VoxelEqualsBruteForceVoxelAverage) {
  const OrganizedCloud c = gridCloud(40, 50, 9, 0.05);
  auto s = configuredStage("filters.voxel", "{leaf_m: 0.5}");
  PipelineData d;
  d.cloud = c;
  const DataPtr out = runStage(*s, d);
  EXPECT_EQ(out->cloud->rows, 1);
  EXPECT_EQ(out->results["filters.voxel"]["tiles"].get<std::size_t>(), 1u);
  expectVoxelsEqual(*out->cloud, c, 0.5f);
}

TEST(Stages, VoxelSplitsACloudWhoseVoxelIndexWouldOverflow) {
  // Clusters 2 km apart with a 1 cm leaf: 2e5 voxels per axis, 8e15 in all > INT32_MAX.
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(0.0f, 0.2f);
  OrganizedCloud c;
  for (const float base : {0.0f, 1000.0f, -1000.0f})
    for (int i = 0; i < 300; ++i) c.points.push_back(CloudPoint{base + u(rng), base * 0.5f + u(rng), -base + u(rng), 1.0f});
  c.rows = 1;
  c.cols = static_cast<int>(c.points.size());
  ASSERT_TRUE(voxelGridExtent(c, 0.01).overflows());
  auto s = configuredStage("filters.voxel", "{leaf_m: 0.01}");
  PipelineData d;
  d.cloud = c;
  const DataPtr out = runStage(*s, d);
  EXPECT_GT(out->results["filters.voxel"]["tiles"].get<std::size_t>(), 1u);
  EXPECT_LT(out->cloud->size(), c.size());  // never the input passed through
  expectVoxelsEqual(*out->cloud, c, 0.01f);
}

TEST(Stages, OutliersRemovesInjectedOutliersAndMatchesBruteForce) {
  // 400 points on a 20 x 20 grid (0.1 m spacing) + 8 far outliers; organized 1 row... use 24 x 17 grid.
  std::mt19937 rng(6);
  std::uniform_real_distribution<float> j(-0.01f, 0.01f);
  OrganizedCloud c;
  c.rows = 17;
  c.cols = 24;
  for (int r = 0; r < c.rows; ++r)
    for (int k = 0; k < c.cols; ++k) c.points.push_back(CloudPoint{0.1f * k + j(rng), 0.1f * r + j(rng), 2.0f + j(rng), 1.0f});
  std::set<std::size_t> injected;
  for (std::size_t i = 5; i < c.points.size(); i += 51) {
    c.points[i].z += 3.0f + 0.3f * static_cast<float>(injected.size());
    injected.insert(i);
  }
  c.points[7] = CloudPoint{kNaN, kNaN, kNaN, kNaN};
  // Brute force of the statistical criterion (k nearest, mean distance, mean + 1 sigma, sample sigma).
  const int k = 6;
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < c.points.size(); ++i)
    if (std::isfinite(c.points[i].x)) idx.push_back(i);
  std::vector<double> md(idx.size());
  for (std::size_t a = 0; a < idx.size(); ++a) {
    std::vector<double> dist;
    const CloudPoint& p = c.points[idx[a]];
    for (std::size_t b = 0; b < idx.size(); ++b)
      if (a != b) {
        const CloudPoint& q = c.points[idx[b]];
        const float dx = p.x - q.x, dy = p.y - q.y, dz = p.z - q.z;
        dist.push_back(std::sqrt(static_cast<double>(dx * dx + dy * dy + dz * dz)));
      }
    std::sort(dist.begin(), dist.end());
    double s = 0;
    for (int n = 0; n < k; ++n) s += dist[static_cast<std::size_t>(n)];
    md[a] = s / k;
  }
  double sum = 0, sq = 0;
  for (const double v : md) {
    sum += v;
    sq += v * v;
  }
  const double n = static_cast<double>(md.size());
  const double thr = sum / n + 1.0 * std::sqrt((sq - sum * sum / n) / (n - 1));
  std::set<std::size_t> removed;
  for (std::size_t a = 0; a < idx.size(); ++a)
    if (md[a] > thr) removed.insert(idx[a]);
  for (const auto i : injected) EXPECT_TRUE(removed.count(i)) << i;

  auto s = configuredStage("filters.outliers", "{mean_k: 6, stddev_mult: 1.0}");
  PipelineData d;
  d.cloud = c;
  const DataPtr out = runStage(*s, d);
  ASSERT_EQ(out->cloud->rows, 17);
  ASSERT_EQ(out->cloud->cols, 24);
  for (std::size_t i = 0; i < c.points.size(); ++i) {
    if (!std::isfinite(c.points[i].x)) continue;
    EXPECT_EQ(std::isnan(out->cloud->points[i].x), removed.count(i) > 0) << i;
  }
  EXPECT_EQ(out->results["filters.outliers"]["removed_points"].get<std::size_t>(), removed.size());
}

// ---- writers ----------------------------------------------------------------------------------

TEST(Stages, WritersPcdAndSummaryWriteWhatTheyWereGiven) {
  const std::string dir = test::tmpDir("writers");
  const OrganizedCloud c = gridCloud(6, 9, 1, 0.3);
  writeCloudPcd(dir + "/in.pcd", c, PcdEncoding::Binary);
  test::writeText(dir + "/p.yaml",
                  "- {type: readers.pcd, params: {filename: " + dir + "/in.pcd}}\n"
                  "- {type: writers.pcd, params: {filename: '{stem}_out.pcd', encoding: ascii}}\n"
                  "- {type: writers.summary}\n");
  const RunResult r = runPipeline(loadPipeline(dir + "/p.yaml"), RunOptions{"", dir + "/out"});
  ASSERT_EQ(r.outputs.size(), 2u);
  const OrganizedCloud back = readCloudPcd(dir + "/out/in_out.pcd");
  ASSERT_EQ(back.rows, 6);
  ASSERT_EQ(back.cols, 9);
  for (std::size_t i = 0; i < c.points.size(); ++i) {
    if (std::isnan(c.points[i].x)) EXPECT_TRUE(std::isnan(back.points[i].x));
    else EXPECT_EQ(back.points[i].x, c.points[i].x);
  }
  EXPECT_NE(test::slurp(dir + "/out/in_out.pcd").find("DATA ascii"), std::string::npos);
  const auto j = nlohmann::json::parse(test::slurp(dir + "/out/in.summary.json"));
  EXPECT_EQ(j["input"], dir + "/in.pcd");
  ASSERT_EQ(j["stages"].size(), 3u);
  EXPECT_EQ(j["stages"][0]["type"], "readers.pcd");
  EXPECT_EQ(j["stages"][0]["points_out"].get<std::size_t>(), c.validCount());
  EXPECT_EQ(j["cloud"]["finite_points"].get<std::size_t>(), c.validCount());
  EXPECT_TRUE(j["cloud"]["organized"].get<bool>());
  EXPECT_EQ(j["results"]["readers.pcd"]["points"].get<std::size_t>(), c.size());
}

/// Width and height of a PNG from its IHDR chunk (bytes 16-23, big-endian).
std::pair<int, int> pngSize(const std::string& bytes) {
  if (bytes.size() < 24 || bytes.compare(1, 3, "PNG") != 0) return {0, 0};
  auto be32 = [&](std::size_t o) {
    return (int(std::uint8_t(bytes[o])) << 24) | (int(std::uint8_t(bytes[o + 1])) << 16) |
           (int(std::uint8_t(bytes[o + 2])) << 8) | int(std::uint8_t(bytes[o + 3]));
  };
  return {be32(16), be32(20)};
}

TEST(Stages, WritersSnapshotWritesPngsOfTheSizeAsked) {
  const std::string dir = test::tmpDir("snapshot");
  OrganizedCloud c;  // two planes side by side, 40 x 60
  c.rows = 40;
  c.cols = 60;
  for (int r = 0; r < c.rows; ++r)
    for (int q = 0; q < c.cols; ++q) {
      const float x = 0.05f * (q - 30), y = 0.05f * (r - 20);
      c.points.push_back(CloudPoint{x, y, q < 30 ? 3.0f + 0.2f * x : 3.0f - 0.5f * x, 1.0f});
    }
  writeCloudPcd(dir + "/in.pcd", c, PcdEncoding::Binary);
  test::writeText(dir + "/p.yaml",
                  "- {type: readers.pcd, params: {filename: " + dir + "/in.pcd}}\n"
                  "- {type: writers.snapshot, params: {filename: '{stem}_h.png', width: 320, height: 200, view: front}}\n"
                  "- {type: filters.planes, params: {method: ransac, min_points: 100}}\n"
                  "- {type: writers.snapshot, tag: labels, params: {filename: '{stem}_l.png', color: label, width: 64, height: 48}}\n");
  const RunResult r = runPipeline(loadPipeline(dir + "/p.yaml"), RunOptions{"", dir + "/out"});
  ASSERT_EQ(r.outputs.size(), 2u);
  EXPECT_EQ(pngSize(test::slurp(dir + "/out/in_h.png")), std::make_pair(320, 200));
  EXPECT_EQ(pngSize(test::slurp(dir + "/out/in_l.png")), std::make_pair(64, 48));
  // Colouring by label without planes upstream is an error naming the stage, and nothing is written.
  test::writeText(dir + "/q.yaml",
                  "- {type: readers.pcd, params: {filename: " + dir + "/in.pcd}}\n"
                  "- {type: writers.snapshot, params: {filename: x.png, color: label}}\n");
  try {
    runPipeline(loadPipeline(dir + "/q.yaml"), RunOptions{"", dir + "/out2"});
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("writers.snapshot"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(test::slurp(dir + "/out2/x.png").empty());
}

}  // namespace
}  // namespace rangenav
