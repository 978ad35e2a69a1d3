// The conversion table's exit points and the per-process table cache (sharedConversionTable).
#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "camera/ConversionTable.hpp"
#include "camera/ModelConfig.hpp"
#include "camera/ScannerModel.hpp"
#include "core/Error.hpp"

using namespace rangenav;

namespace {
ScannerParams smallCamera(double nod_deg) {
  ScannerParams p = profile("perceptron5000-paper");
  p.rows = 37;
  p.cols = 53;
  p.nod_angle_rad = nod_deg * 3.14159265358979323846 / 180.0;
  p.h_offset_rad = 0.01;
  p.v_offset_rad = -0.02;
  return p;
}
}  // namespace

TEST(ConversionTable, ExitPointsAreTheModelsRayOriginsExactly) {
  for (ModelKind kind : {ModelKind::Mirror, ModelKind::Orthogonal, ModelKind::AzimuthElevation}) {
    ScannerParams p = smallCamera(44.0);
    p.model = kind;
    const ScannerModel m(p);
    const ConversionTable t(m);
    ASSERT_EQ(t.exitPoints().size(), static_cast<std::size_t>(p.rows) * p.cols);
    double largest = 0;
    for (int r = 0; r < p.rows; ++r)
      for (int c = 0; c < p.cols; ++c) {
        const Eigen::Vector3d& e = t.exitPoints()[static_cast<std::size_t>(r) * p.cols + c];
        EXPECT_EQ(e, m.ray(r, c).origin) << toString(kind) << " row " << r << " col " << c;
        largest = std::max(largest, e.norm());
      }
    if (kind == ModelKind::Mirror) EXPECT_GT(largest, 1e-3);  // p_n is not the origin off-centre
    else EXPECT_EQ(largest, 0.0);
  }
}

TEST(TableCache, OneTablePerDistinctGeometry) {
  const ScannerParams a = smallCamera(41.0);
  const TableCacheStats before = tableCacheStats();
  const auto t1 = sharedConversionTable(a);
  const auto t2 = sharedConversionTable(a);
  ScannerParams relabelled = a;
  relabelled.profile = "another label";
  const auto t3 = sharedConversionTable(relabelled);
  EXPECT_EQ(t1.get(), t2.get());
  EXPECT_EQ(t1.get(), t3.get());  // the label does not change the geometry
  ScannerParams other = a;
  other.nod_angle_rad += 1e-9;  // any field that changes the geometry gives another table
  const auto t4 = sharedConversionTable(other);
  EXPECT_NE(t1.get(), t4.get());
  EXPECT_EQ(t4->params().nod_angle_rad, other.nod_angle_rad);
  const TableCacheStats after = tableCacheStats();
  EXPECT_EQ(after.builds - before.builds, 2u);
  EXPECT_EQ(after.hits - before.hits, 2u);
  // The shared table converts exactly as a table built on its own.
  RangeImage img(a.rows, a.cols);
  for (std::size_t i = 0; i < img.size(); ++i) {
    img.range[i] = static_cast<double>((i * 37) % 4096);
    img.valid[i] = i % 5 != 0;
  }
  const OrganizedCloud x = t1->convert(img), y = ConversionTable(ScannerModel(a)).convert(img);
  ASSERT_EQ(x.validCount(), img.validCount());
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!img.valid[i]) continue;
    EXPECT_EQ(x.points[i].x, y.points[i].x);
    EXPECT_EQ(x.points[i].z, y.points[i].z);
  }
}

TEST(TableCache, ConcurrentCallersShareOneBuild) {
  const ScannerParams p = smallCamera(47.5);
  const TableCacheStats before = tableCacheStats();
  std::vector<const ConversionTable*> got(8, nullptr);
  std::vector<std::shared_ptr<const ConversionTable>> keep(8);
  std::atomic<bool> go{false};
  std::vector<std::thread> threads;
  for (int i = 0; i < 8; ++i)
    threads.emplace_back([&, i] {
      while (!go) std::this_thread::yield();
      keep[i] = sharedConversionTable(p);
      got[i] = keep[i].get();
    });
  go = true;
  for (auto& t : threads) t.join();
  for (int i = 1; i < 8; ++i) EXPECT_EQ(got[i], got[0]);
  EXPECT_EQ(tableCacheStats().builds - before.builds, 1u);
}

TEST(TableCache, KeepsTheMostRecentlyUsedTables) {
  const ScannerParams first = smallCamera(30.0);
  const auto t0 = sharedConversionTable(first);
  for (std::size_t i = 1; i <= kTableCacheSize; ++i) (void)sharedConversionTable(smallCamera(30.0 + i));
  // `first` was evicted: asking again builds a new table (the old one lives on with its holder).
  const TableCacheStats before = tableCacheStats();
  const auto t1 = sharedConversionTable(first);
  EXPECT_EQ(tableCacheStats().builds - before.builds, 1u);
  EXPECT_NE(t0.get(), t1.get());
  // The most recent one is still there.
  const TableCacheStats mid = tableCacheStats();
  (void)sharedConversionTable(smallCamera(30.0 + kTableCacheSize));
  EXPECT_EQ(tableCacheStats().builds, mid.builds);
}

TEST(TableCache, AModelThatDoesNotBuildIsNotKept) {
  ScannerParams bad = smallCamera(45.0);
  bad.rows = 0;
  const TableCacheStats before = tableCacheStats();
  EXPECT_THROW((void)sharedConversionTable(bad), Error);
  EXPECT_THROW((void)sharedConversionTable(bad), Error);
  EXPECT_EQ(tableCacheStats().builds - before.builds, 2u);  // tried again, not served from the cache
}
