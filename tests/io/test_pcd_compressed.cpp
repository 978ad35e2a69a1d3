// writers.pcd's binary_compressed path (our buffer around pcl::lzfCompress) against PCL's own
// pcl::PCDWriter::writeBinaryCompressed: the same bytes for a 512 x 512 cloud with NaN holes, and
// the file reads back bit for bit through pcl::PCDReader and through our reader.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <random>
#include <sstream>

#include "io/CloudIO.hpp"
#include "tests/io/IoTestUtil.hpp"

namespace rangenav {
namespace {

using namespace test;  // tests/io/IoTestUtil.hpp

OrganizedCloud roomLikeCloud(int rows, int cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  OrganizedCloud c;
  c.rows = rows;
  c.cols = cols;
  c.points.resize(static_cast<std::size_t>(rows) * cols);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int r = 0; r < rows; ++r)
    for (int k = 0; k < cols; ++k) {
      CloudPoint& p = c.points[static_cast<std::size_t>(r) * cols + k];
      if (u(rng) < 0.05f || (r > rows / 2 && k < cols / 4)) {  // scattered holes and a blank block
        p = CloudPoint{nan, nan, nan, nan};
        continue;
      }
      const float z = 2.0f + 0.3f * std::sin(0.01f * r) + 0.001f * u(rng);
      p = CloudPoint{(k - cols / 2) * 0.004f * z, (r - rows / 2) * 0.004f * z, z, std::floor(255 * u(rng))};
    }
  return c;
}

pcl::PCLPointCloud2 asPcl(const OrganizedCloud& c) {
  pcl::PointCloud<pcl::PointXYZI> pc(static_cast<std::uint32_t>(c.cols), static_cast<std::uint32_t>(c.rows));
  for (std::size_t i = 0; i < c.points.size(); ++i) {
    pc[i].x = c.points[i].x;
    pc[i].y = c.points[i].y;
    pc[i].z = c.points[i].z;
    pc[i].intensity = c.points[i].intensity;
  }
  pc.is_dense = false;
  pcl::PCLPointCloud2 blob;
  pcl::toPCLPointCloud2(pc, blob);
  return blob;
}

bool sameFloat(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(PcdBinaryCompressed, SameBytesAsPclWriterAndReadsBackBitForBit) {
  const std::string dir = testDir();
  for (const auto& [rows, cols] : {std::pair<int, int>{512, 512}, {3, 5}, {1, 1}}) {
    const OrganizedCloud c = roomLikeCloud(rows, cols, 7u + static_cast<unsigned>(rows));
    const std::string path = dir + "/c.pcd";
    writeCloudPcd(path, c, PcdEncoding::BinaryCompressed);

    std::ostringstream theirs;
    pcl::PCDWriter writer;
    ASSERT_EQ(writer.writeBinaryCompressed(theirs, asPcl(c)), 0);
    EXPECT_EQ(readBytes(path), theirs.str()) << rows << "x" << cols;

    pcl::PointCloud<pcl::PointXYZI> back;
    ASSERT_EQ(pcl::PCDReader().read(path, back), 0);
    ASSERT_EQ(back.width, static_cast<std::uint32_t>(cols));
    ASSERT_EQ(back.height, static_cast<std::uint32_t>(rows));
    const OrganizedCloud ours = readCloudPcd(path);
    ASSERT_EQ(ours.points.size(), c.points.size());
    for (std::size_t i = 0; i < c.points.size(); ++i) {
      const CloudPoint& p = c.points[i];
      ASSERT_TRUE(sameFloat(back[i].x, p.x) && sameFloat(back[i].y, p.y) && sameFloat(back[i].z, p.z) &&
                  sameFloat(back[i].intensity, p.intensity))
          << "PCL reader, point " << i;
      ASSERT_TRUE(sameFloat(ours.points[i].x, p.x) && sameFloat(ours.points[i].y, p.y) && sameFloat(ours.points[i].z, p.z) &&
                  sameFloat(ours.points[i].intensity, p.intensity))
          << "our reader, point " << i;
    }
  }
}

}  // namespace
}  // namespace rangenav
