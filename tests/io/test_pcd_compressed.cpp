// writers.pcd's binary_compressed path (field-major planes, our LZF encoder) against PCL's own
// pcl::PCDWriter::writeBinaryCompressed: the same header and, decoded by pcl::lzfDecompress, the
// same data for clouds with NaN holes; the file reads back bit for bit through pcl::PCDReader and
// through our reader; LZF streams of awkward inputs decode to their input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <pcl/io/lzf.h>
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

/// A binary_compressed PCD split into its header (through the DATA line) and its decoded data.
std::pair<std::string, std::string> decodedPcd(const std::string& bytes) {
  const std::string data_line = "DATA binary_compressed\n";
  const std::size_t at = bytes.find(data_line);
  EXPECT_NE(at, std::string::npos);
  if (at == std::string::npos) return {};
  const std::size_t start = at + data_line.size();
  std::uint32_t packed = 0, raw = 0;
  EXPECT_GE(bytes.size(), start + 8);
  std::memcpy(&packed, bytes.data() + start, 4);
  std::memcpy(&raw, bytes.data() + start + 4, 4);
  EXPECT_EQ(bytes.size(), start + 8 + packed) << "no bytes after the compressed data";
  std::string data(raw, '\0');
  if (raw > 0) {
    EXPECT_EQ(pcl::lzfDecompress(bytes.data() + start + 8, packed, data.data(), raw), raw);
  }
  return {bytes.substr(0, start), data};
}

bool sameFloat(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(PcdBinaryCompressed, SameHeaderAndDataAsPclWriterAndReadsBackBitForBit) {
  const std::string dir = testDir();
  for (const auto& [rows, cols] : {std::pair<int, int>{512, 512}, {3, 5}, {1, 1}}) {
    const OrganizedCloud c = roomLikeCloud(rows, cols, 7u + static_cast<unsigned>(rows));
    const std::string path = dir + "/c.pcd";
    writeCloudPcd(path, c, PcdEncoding::BinaryCompressed);

    std::ostringstream theirs;
    pcl::PCDWriter writer;
    ASSERT_EQ(writer.writeBinaryCompressed(theirs, asPcl(c)), 0);
    const auto [our_header, our_data] = decodedPcd(readBytes(path));
    const auto [pcl_header, pcl_data] = decodedPcd(theirs.str());
    EXPECT_EQ(our_header, pcl_header) << rows << "x" << cols;
    EXPECT_EQ(our_data, pcl_data) << rows << "x" << cols;
    if (rows == 512) {
      // The encoder finds the repeats: the NaN holes and the flat block compress.
      EXPECT_LT(readBytes(path).size(), our_data.size() * 9 / 10);
      EXPECT_LT(readBytes(path).size(), theirs.str().size() * 11 / 10);  // within 10 % of liblzf's size
    }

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

TEST(PcdBinaryCompressed, LzfStreamsOfAwkwardDataDecodeToTheirInput) {
  // Long runs (matches of the maximum length 264, overlapping references), periodic data at the
  // maximum distance 8192 and just past it, random bytes (literal runs only), tiny inputs.
  std::mt19937 rng(3);
  std::vector<std::string> inputs;
  inputs.emplace_back(100000, 'a');
  std::string periodic(40000, '\0');
  for (std::size_t i = 0; i < periodic.size(); ++i) periodic[i] = static_cast<char>((i % 8192) * 7 + (i / 8192 == 2 ? 1 : 0));
  inputs.push_back(periodic);
  std::string noise(50000, '\0');
  for (auto& c : noise) c = static_cast<char>(rng());
  inputs.push_back(noise);
  std::string mixed;
  for (int k = 0; k < 300; ++k) mixed += noise.substr(static_cast<std::size_t>(rng() % 1000), rng() % 300) + std::string(rng() % 40, 'x');
  inputs.push_back(mixed);
  for (std::size_t n = 1; n <= 9; ++n) inputs.push_back(noise.substr(0, n));
  inputs.push_back("abcabcabcabc");
  const std::string dir = testDir();
  for (const std::string& in : inputs) {
    // The bytes go through writeCloudPcd as the floats of a one-row cloud (zero-padded to whole
    // points), and come back through pcl::lzfDecompress.
    const std::size_t floats = (in.size() + 15) / 16 * 4;
    std::string padded = in;
    padded.resize(floats * 4, '\0');
    OrganizedCloud c;
    c.rows = 1;
    c.cols = static_cast<int>(floats / 4);
    c.points.resize(floats / 4);
    std::memcpy(c.points.data(), padded.data(), padded.size());
    const std::string path = dir + "/bytes.pcd";
    writeCloudPcd(path, c, PcdEncoding::BinaryCompressed);
    const auto [header, data] = decodedPcd(readBytes(path));
    // Field-major: plane x holds bytes 0-3 of every point, then y, z, intensity.
    std::string soa;
    for (int f = 0; f < 4; ++f)
      for (std::size_t p = 0; p < c.points.size(); ++p) soa += padded.substr(16 * p + 4 * static_cast<std::size_t>(f), 4);
    ASSERT_EQ(data, soa) << in.size() << " bytes";
  }
}

}  // namespace
}  // namespace rangenav
