// readers.pcd on files that PCL itself writes: every encoding, organized or not, NaNs, XYZ, XYZI,
// XYZRGB, XYZRGBA, with normals; PLY (ascii and binary); malformed files name the file.
#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <random>

#include "tests/pipeline/PipelineTestUtil.hpp"

namespace rangenav {
namespace {

template <typename PointT>
pcl::PointCloud<PointT> makeCloud(bool organized, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  pcl::PointCloud<PointT> c;
  c.width = organized ? 7 : 35;
  c.height = organized ? 5 : 1;
  c.resize(35);
  c.is_dense = false;
  for (std::size_t i = 0; i < c.size(); ++i) {
    PointT p;
    p.x = u(rng);
    p.y = u(rng);
    p.z = u(rng);
    if (i % 6 == 4) p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
    if constexpr (pcl::traits::has_intensity_v<PointT>) p.intensity = static_cast<float>(i) * 0.5f;
    if constexpr (pcl::traits::has_color_v<PointT>) { p.r = 10; p.g = 20; p.b = 30; }
    if constexpr (pcl::traits::has_normal_v<PointT>) { p.normal_x = 0; p.normal_y = 0; p.normal_z = 1; }
    c[i] = p;
  }
  return c;
}

DataPtr readWithStage(const std::string& path) {
  auto s = test::configuredStage("readers.pcd", "{filename: '" + path + "'}");
  return test::runStage(*s, PipelineData{});
}

template <typename PointT>
void checkAllEncodings(const std::string& dir, const std::string& name) {
  for (const bool organized : {true, false})
    for (int enc = 0; enc < 3; ++enc) {
      SCOPED_TRACE(name + (organized ? " organized" : " unorganized") + " encoding " + std::to_string(enc));
      const pcl::PointCloud<PointT> c = makeCloud<PointT>(organized, 17 + enc);
      const std::string path = dir + "/" + name + (organized ? "_org" : "_flat") + std::to_string(enc) + ".pcd";
      pcl::PCDWriter w;
      const int rc = enc == 0 ? w.writeASCII(path, c, 8) : enc == 1 ? w.writeBinary(path, c) : w.writeBinaryCompressed(path, c);
      ASSERT_EQ(rc, 0);
      const DataPtr d = readWithStage(path);
      ASSERT_TRUE(d->cloud);
      EXPECT_EQ(d->cloud->rows, static_cast<int>(c.height));
      EXPECT_EQ(d->cloud->cols, static_cast<int>(c.width));
      ASSERT_EQ(d->cloud->size(), c.size());
      for (std::size_t i = 0; i < c.size(); ++i) {
        const CloudPoint& q = d->cloud->points[i];
        if (!std::isfinite(c[i].x)) {
          EXPECT_TRUE(std::isnan(q.x) && std::isnan(q.y) && std::isnan(q.z)) << i;
          continue;
        }
        const float tol = enc == 0 ? 1e-6f * 4 : 0.0f;  // ascii: 8 significant digits
        EXPECT_NEAR(q.x, c[i].x, tol);
        EXPECT_NEAR(q.y, c[i].y, tol);
        EXPECT_NEAR(q.z, c[i].z, tol);
        if constexpr (pcl::traits::has_intensity_v<PointT>) EXPECT_EQ(q.intensity, c[i].intensity);
        else EXPECT_TRUE(std::isnan(q.intensity));
      }
    }
}

TEST(ReadersPcd, ReadsEveryEncodingAndPointTypePclWrites) {
  const std::string dir = test::tmpDir("pcd_types");
  checkAllEncodings<pcl::PointXYZ>(dir, "xyz");
  checkAllEncodings<pcl::PointXYZI>(dir, "xyzi");
  checkAllEncodings<pcl::PointXYZRGB>(dir, "xyzrgb");
  checkAllEncodings<pcl::PointXYZRGBA>(dir, "xyzrgba");
  checkAllEncodings<pcl::PointNormal>(dir, "normal");
  checkAllEncodings<pcl::PointXYZINormal>(dir, "xyzinormal");
}

TEST(ReadersPcd, ReadsPly) {
  const std::string dir = test::tmpDir("ply");
  const auto c = makeCloud<pcl::PointXYZI>(false, 3);
  pcl::PointCloud<pcl::PointXYZI> finite;
  for (const auto& p : c)
    if (std::isfinite(p.x)) finite.push_back(p);
  for (const bool binary : {false, true}) {
    const std::string path = dir + (binary ? "/b.ply" : "/a.ply");
    ASSERT_EQ(pcl::io::savePLYFile(path, finite, binary), 0);
    const DataPtr d = readWithStage(path);
    ASSERT_EQ(d->cloud->size(), finite.size());
    for (std::size_t i = 0; i < finite.size(); ++i) {
      EXPECT_NEAR(d->cloud->points[i].x, finite[i].x, 1e-5);
      EXPECT_NEAR(d->cloud->points[i].z, finite[i].z, 1e-5);
      EXPECT_NEAR(d->cloud->points[i].intensity, finite[i].intensity, 1e-5);
    }
  }
}

TEST(ReadersPcd, MalformedFilesNameTheFile) {
  const std::string dir = test::tmpDir("pcd_bad");
  const auto c = makeCloud<pcl::PointXYZ>(false, 1);
  pcl::PCDWriter w;
  ASSERT_EQ(w.writeBinary(dir + "/full.pcd", c), 0);
  const std::string bytes = test::slurp(dir + "/full.pcd");
  test::writeText(dir + "/truncated.pcd", bytes.substr(0, bytes.size() - 40));
  std::string lie = bytes;
  lie.replace(lie.find("POINTS 35"), 9, "POINTS 99");
  test::writeText(dir + "/lies.pcd", lie);
  test::writeText(dir + "/broken.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n");
  for (const std::string name : {"truncated.pcd", "lies.pcd", "broken.ply", "missing.pcd"}) {
    try {
      readWithStage(dir + "/" + name);
      ADD_FAILURE() << name << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace rangenav
