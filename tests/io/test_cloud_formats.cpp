// Cloud files in every format: PLY and XYZ written and read back, PLY opened with PCL's own
// reader, the choice of format and of invalid points, headers read alone, labels and colours.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <pcl/io/ply_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "core/Error.hpp"
#include "io/CloudIO.hpp"
#include "io/RangeIO.hpp"
#include "tests/io/IoTestUtil.hpp"

namespace rangenav {
namespace {

using test::expectError;
using test::readBytes;
using test::testDir;
using test::writeBytes;

/// rows x cols points on a tilted plane, seeded noise, every `hole`-th point invalid (NaN).
OrganizedCloud holeyCloud(int rows, int cols, int hole, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.01f, 0.01f);
  OrganizedCloud c;
  c.rows = rows;
  c.cols = cols;
  for (int r = 0; r < rows; ++r)
    for (int k = 0; k < cols; ++k) {
      const float nan = std::numeric_limits<float>::quiet_NaN();
      const bool invalid = (r * cols + k) % hole == 0;
      c.points.push_back(invalid ? CloudPoint{nan, nan, nan, nan}
                                 : CloudPoint{0.1f * k + u(rng), 0.1f * r + u(rng), 2.0f + 0.05f * k + u(rng),
                                              static_cast<float>(r * cols + k)});
    }
  return c;
}

bool samePoint(const CloudPoint& a, const CloudPoint& b) {
  auto same = [](float x, float y) { return (std::isnan(x) && std::isnan(y)) || x == y; };
  return same(a.x, b.x) && same(a.y, b.y) && same(a.z, b.z) && same(a.intensity, b.intensity);
}

TEST(CloudFormats, FormatComesFromTheExtensionAndUnknownOnesAreRefused) {
  EXPECT_EQ(cloudFormatFromExtension("a/b.PLY"), CloudFormat::Ply);
  EXPECT_EQ(cloudFormatFromExtension("b.pcd"), CloudFormat::Pcd);
  EXPECT_EQ(cloudFormatFromExtension("b.xyz"), CloudFormat::Xyz);
  EXPECT_EQ(cloudFormatFromExtension("b.asc"), CloudFormat::Xyz);
  EXPECT_EQ(cloudFormatFromExtension("dir.d/noext"), std::nullopt);
  expectError<InputError>([] { cloudFormatFromExtension("x.las"); }, {"x.las", "'.las'", ".ply"});
  const std::string dir = testDir();
  const OrganizedCloud c = holeyCloud(3, 4, 5, 1);
  expectError<InputError>([&] { writeCloud(dir + "/x.obj", c); }, {"x.obj", "extension"});
  expectError<InputError>([&] { writeCloud(dir + "/noext", c); }, {"noext", "without an extension"});
  EXPECT_FALSE(test::exists(dir + "/x.obj"));
  expectError<InputError>([] { cloudFormatFromString("las"); }, {"--format", "'las'"});
  expectError<InputError>([] { invalidPointsFromString("zero"); }, {"--invalid", "drop or nan"});
  // An explicit format wins over a name without an extension.
  CloudWriteOptions o;
  o.format = CloudFormat::Ply;
  EXPECT_EQ(writeCloud(dir + "/noext", c, o).format, CloudFormat::Ply);
  EXPECT_EQ(readBytes(dir + "/noext").rfind("ply\n", 0), 0u);
}

TEST(CloudFormats, PlyRoundTripsInBothEncodingsDroppingOrKeepingInvalidPoints) {
  const std::string dir = testDir();
  const OrganizedCloud c = holeyCloud(6, 7, 4, 2);
  for (PcdEncoding enc : {PcdEncoding::Binary, PcdEncoding::Ascii}) {
    CloudWriteOptions o;
    o.encoding = enc;
    const std::string path = dir + "/c" + toString(enc) + ".ply";
    const CloudWriteResult w = writeCloud(path, c, o);  // default for PLY: drop
    EXPECT_EQ(w.invalid, InvalidPoints::Drop);
    EXPECT_EQ(w.points_written, c.validCount());
    EXPECT_EQ(w.invalid_dropped, c.size() - c.validCount());
    EXPECT_FALSE(w.organized);
    const CloudFileData back = readCloudFile(path);
    EXPECT_EQ(back.format, CloudFormat::Ply);
    EXPECT_EQ(back.encoding, enc == PcdEncoding::Ascii ? "ascii" : "binary_little_endian");
    EXPECT_TRUE(back.has_intensity);
    ASSERT_EQ(back.cloud.size(), c.validCount());
    std::size_t k = 0;
    for (const auto& p : c.points)
      if (isFinite(p)) {
        EXPECT_TRUE(samePoint(back.cloud.points[k++], p)) << "point " << k;  // shortest float text is exact
      }

    if (enc == PcdEncoding::Ascii) continue;  // PCL's ASCII PLY parser has no NaN token
    o.invalid = InvalidPoints::Keep;
    const std::string kept = dir + "/kept.ply";
    EXPECT_TRUE(writeCloud(kept, c, o).organized);
    const CloudFileData k2 = readCloudFile(kept);
    EXPECT_EQ(k2.cloud.rows, c.rows);
    EXPECT_EQ(k2.cloud.cols, c.cols);
    ASSERT_EQ(k2.cloud.size(), c.size());
    for (std::size_t i = 0; i < c.size(); ++i) EXPECT_TRUE(samePoint(k2.cloud.points[i], c.points[i])) << i;
  }
}

TEST(CloudFormats, PclsPlyReaderSeesNoInvalidPointAsTheOrigin) {
  // CloudCompare and PCL's tools read NaN-laden PLYs as points at (0, 0, 0); ours never give them one.
  const std::string dir = testDir();
  const OrganizedCloud c = holeyCloud(32, 40, 7, 3);
  ASSERT_LT(c.validCount(), c.size());
  for (PcdEncoding enc : {PcdEncoding::Binary, PcdEncoding::Ascii}) {
    CloudWriteOptions o;
    o.encoding = enc;
    const std::string path = dir + "/pcl" + toString(enc) + ".ply";
    writeCloud(path, c, o);
    pcl::PointCloud<pcl::PointXYZI> pc;
    pcl::PLYReader reader;
    ASSERT_EQ(reader.read(path, pc), 0) << path;
    ASSERT_EQ(pc.size(), c.validCount());
    std::size_t k = 0;
    for (const auto& p : c.points) {
      if (!isFinite(p)) continue;
      const auto& q = pc.points[k++];
      EXPECT_TRUE(std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z));
      EXPECT_FALSE(q.x == 0 && q.y == 0 && q.z == 0) << "point " << k - 1 << " at the origin";
      EXPECT_EQ(q.x, p.x);
      EXPECT_EQ(q.z, p.z);
      EXPECT_EQ(q.intensity, p.intensity);
    }
  }
  // Keeping NaN (binary): PCL sees the organized grid with NaN where invalid, still no (0, 0, 0).
  CloudWriteOptions o;
  o.invalid = InvalidPoints::Keep;
  writeCloud(dir + "/nan.ply", c, o);
  pcl::PointCloud<pcl::PointXYZI> pc;
  pcl::PLYReader reader;
  ASSERT_EQ(reader.read(dir + "/nan.ply", pc), 0);
  EXPECT_EQ(pc.width, static_cast<std::uint32_t>(c.cols));
  EXPECT_EQ(pc.height, static_cast<std::uint32_t>(c.rows));
  ASSERT_EQ(pc.size(), c.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    const auto& q = pc.points[i];
    EXPECT_EQ(std::isfinite(q.x), isFinite(c.points[i])) << i;
    EXPECT_FALSE(q.x == 0 && q.y == 0 && q.z == 0) << i;
  }
}

TEST(CloudFormats, XyzTextRoundTripsAndNamesItsColumns) {
  const std::string dir = testDir();
  const OrganizedCloud c = holeyCloud(5, 5, 3, 4);
  const CloudWriteResult w = writeCloud(dir + "/c.xyz", c);
  EXPECT_EQ(w.invalid, InvalidPoints::Drop);
  const std::string text = readBytes(dir + "/c.xyz");
  EXPECT_EQ(text.rfind("// x y z intensity\n", 0), 0u) << text.substr(0, 40);
  EXPECT_EQ(text.find("nan"), std::string::npos);
  const CloudFileData back = readCloudFile(dir + "/c.xyz");
  EXPECT_EQ(back.format, CloudFormat::Xyz);
  EXPECT_EQ(back.fields, (std::vector<std::string>{"x", "y", "z", "intensity"}));
  ASSERT_EQ(back.cloud.size(), c.validCount());
  std::size_t k = 0;
  for (const auto& p : c.points)
    if (isFinite(p)) {
      EXPECT_TRUE(samePoint(back.cloud.points[k++], p));
    }

  // Hand-written files: 3 columns are x y z, 4 add intensity, commas and '#' comments are fine.
  writeBytes(dir + "/three.asc", "# scan\n1 2 3\n4,5,6\n\n");
  const CloudFileData t = readCloudFile(dir + "/three.asc");
  ASSERT_EQ(t.cloud.size(), 2u);
  EXPECT_FALSE(t.has_intensity);
  EXPECT_TRUE(samePoint(t.cloud.points[1], CloudPoint{4, 5, 6, NAN}));
  writeBytes(dir + "/named.xyz", "//Z X Y label\n3 1 2 7\n");
  const CloudFileData n = readCloudFile(dir + "/named.xyz", CloudReadOptions{true});
  EXPECT_TRUE(samePoint(n.cloud.points[0], CloudPoint{1, 2, 3, NAN}));
  ASSERT_TRUE(n.label.has_value());
  EXPECT_EQ((*n.label)[0], 7u);
  writeBytes(dir + "/five.xyz", "1 2 3 4 5\n");
  expectError<FormatError>([&] { readCloudFile(dir + "/five.xyz"); }, {dir + "/five.xyz:1", "5 columns", "// x y z"});
  writeBytes(dir + "/bad.xyz", "1 2 3\n1 2 x\n");
  expectError<FormatError>([&] { readCloudFile(dir + "/bad.xyz"); }, {dir + "/bad.xyz:2", "'x'"});
  writeBytes(dir + "/short.xyz", "1 2 3\n1 2\n");
  expectError<FormatError>([&] { readCloudFile(dir + "/short.xyz"); }, {dir + "/short.xyz:2", "expected 3 values"});
}

TEST(CloudFormats, PcdKeepsNanByDefaultAndDropMakesAnUnorganizedList) {
  const std::string dir = testDir();
  const OrganizedCloud c = holeyCloud(4, 6, 5, 5);
  const CloudWriteResult keep = writeCloud(dir + "/k.pcd", c);
  EXPECT_EQ(keep.invalid, InvalidPoints::Keep);
  EXPECT_TRUE(keep.organized);
  const OrganizedCloud k = readCloud(dir + "/k.pcd");
  EXPECT_EQ(k.rows, 4);
  ASSERT_EQ(k.size(), c.size());
  CloudWriteOptions o;
  o.invalid = InvalidPoints::Drop;
  const CloudWriteResult drop = writeCloud(dir + "/d.pcd", c, o);
  EXPECT_EQ(drop.points_written, c.validCount());
  const OrganizedCloud d = readCloud(dir + "/d.pcd");
  EXPECT_EQ(d.rows, 1);
  EXPECT_EQ(d.size(), c.validCount());
  EXPECT_EQ(d.validCount(), d.size());
  OrganizedCloud none = c;
  for (auto& p : none.points) p.x = NAN;
  expectError<InputError>([&] { writeCloud(dir + "/none.pcd", none, o); }, {"none.pcd", "no valid point"});
  EXPECT_FALSE(test::exists(dir + "/none.pcd"));
}

TEST(CloudFormats, TruthLabelsTravelInEveryFormat) {
  const std::string dir = testDir();
  OrganizedCloud xyz = holeyCloud(3, 5, 4, 6);
  for (auto& p : xyz.points) p.intensity = NAN;  // truth has no intensity
  std::vector<std::uint32_t> label(xyz.size());
  for (std::size_t i = 0; i < label.size(); ++i) label[i] = static_cast<std::uint32_t>(10 + i);
  for (const char* ext : {"pcd", "ply", "xyz"}) {
    const std::string path = dir + "/t." + ext;
    writeCloud(path, xyz, {}, &label);
    const CloudFileData back = readCloudFile(path, CloudReadOptions{true});
    ASSERT_TRUE(back.label.has_value()) << ext;
    std::vector<std::uint32_t> expected;
    for (std::size_t i = 0; i < xyz.size(); ++i)
      if (std::string(ext) == "pcd" || isFinite(xyz.points[i])) expected.push_back(label[i]);
    EXPECT_EQ(*back.label, expected) << ext;
  }
}

TEST(CloudFormats, LabelsAndPackedRgbAreRead) {
  const std::string dir = testDir();
  OrganizedCloud xyz = holeyCloud(4, 4, 5, 7);
  std::vector<std::uint32_t> label(xyz.size());
  for (std::size_t i = 0; i < label.size(); ++i) label[i] = static_cast<std::uint32_t>(i % 3);
  writeTruthPcd(dir + "/t.pcd", xyz, label);
  const CloudFileData f = readCloudFile(dir + "/t.pcd", CloudReadOptions{true});
  ASSERT_TRUE(f.label.has_value());
  EXPECT_EQ(*f.label, label);
  EXPECT_FALSE(f.rgb.has_value());
  EXPECT_FALSE(f.has_intensity);
  EXPECT_EQ(f.cloud.rows, 4);
  EXPECT_FALSE(readCloudFile(dir + "/t.pcd").label.has_value());  // only when asked for
  // PCL's packed rgb (a field holding 0x00RRGGBB), written as ASCII by hand.
  writeBytes(dir + "/c.pcd", "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\n"
                             "COUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n0 0 1 " +
                                 std::to_string((10u << 16) | (20u << 8) | 30u) + "\n1 0 1 " + std::to_string(0xff0000u) + "\n");
  const CloudFileData g = readCloudFile(dir + "/c.pcd", CloudReadOptions{true});
  ASSERT_TRUE(g.rgb.has_value());
  EXPECT_EQ((*g.rgb)[0], 0x0a141eu);
  EXPECT_EQ((*g.rgb)[1], 0xff0000u);
  // PLY red/green/blue vertex properties arrive as the same packed colour.
  writeBytes(dir + "/c.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                             "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n1 2 3 10 20 30\n");
  const CloudFileData h = readCloudFile(dir + "/c.ply", CloudReadOptions{true});
  ASSERT_TRUE(h.rgb.has_value());
  EXPECT_EQ((*h.rgb)[0], 0x0a141eu);
  expectError<InputError>([&] { readCloudFile(dir + "/missing.pcd"); }, {"missing.pcd"});
  writeBytes(dir + "/junk.bin", std::string("\x01\x02\x03 not a cloud", 16));
  expectError<FormatError>([&] { readCloudFile(dir + "/junk.bin"); }, {"junk.bin", "unknown cloud format"});
}

TEST(CloudFormats, ProbeReadsTheHeaderOnly) {
  const std::string dir = testDir();
  const OrganizedCloud c = holeyCloud(8, 8, 3, 8);
  writeCloud(dir + "/c.pcd", c, {std::nullopt, PcdEncoding::Binary, std::nullopt});
  writeCloud(dir + "/c.ply", c);
  // Cut both files after their headers: a probe still answers, a reader refuses.
  for (const char* name : {"c.pcd", "c.ply"}) {
    const std::string bytes = readBytes(dir + "/" + name);
    const std::size_t end = bytes.find(std::string(name) == std::string("c.pcd") ? "DATA binary\n" : "end_header\n");
    ASSERT_NE(end, std::string::npos);
    writeBytes(dir + "/cut_" + name, bytes.substr(0, bytes.find('\n', end) + 1 + 5));
  }
  const FileProbe p = probeFile(dir + "/cut_c.pcd");
  EXPECT_EQ(p.kind, FileProbe::Kind::Cloud);
  EXPECT_EQ(p.format, "pcd");
  EXPECT_EQ(p.encoding, "binary");
  EXPECT_EQ(p.fields, (std::vector<std::string>{"x", "y", "z", "intensity"}));
  EXPECT_THROW(readCloudFile(dir + "/cut_c.pcd"), FormatError);
  const FileProbe q = probeFile(dir + "/cut_c.ply");
  EXPECT_EQ(q.format, "ply");
  EXPECT_EQ(q.encoding, "binary_little_endian");
  EXPECT_EQ(q.fields, (std::vector<std::string>{"x", "y", "z", "intensity"}));
  RangeImage img(2, 3);
  img.range = {1, 2, 3, 4, 5, 6};
  img.valid.assign(6, 1);
  writeRangeImage(dir + "/r.pcd", img);
  EXPECT_EQ(probeFile(dir + "/r.pcd").kind, FileProbe::Kind::RangeImage);
  writeRangeImage(dir + "/r.pgm", img);
  EXPECT_EQ(probeFile(dir + "/r.pgm").format, "pgm");
  writeBytes(dir + "/junk", "hello\n");
  expectError<FormatError>([&] { probeFile(dir + "/junk"); }, {"junk", "unknown format"});
}

TEST(CloudFormats, DescribeCoversPlyAndXyz) {
  const std::string dir = testDir();
  const OrganizedCloud c = holeyCloud(4, 5, 3, 9);
  writeCloud(dir + "/c.ply", c);
  writeCloud(dir + "/c.xyz", c);
  for (const char* name : {"c.ply", "c.xyz"}) {
    const auto j = nlohmann::json::parse(describeFile(dir + "/" + name));
    EXPECT_EQ(j["kind"], "cloud");
    EXPECT_EQ(j["format"], std::string(name).substr(2));
    EXPECT_EQ(j["valid_pixels"], c.validCount());
    EXPECT_EQ(j["rows"], 1);
  }
  EXPECT_EQ(nlohmann::json::parse(describeFile(dir + "/c.ply"))["encoding"], "binary_little_endian");
  EXPECT_EQ(nlohmann::json::parse(describeFile(dir + "/c.ply", {}, "shown.ply"))["file"], "shown.ply");
}

TEST(CloudFormats, PgmTakesItsIntensityFromTheFileBesideIt) {
  const std::string dir = testDir();
  RangeImage img(2, 3);
  img.range = {0, 200, 300, 400, 0, 600};
  for (std::size_t i = 0; i < img.size(); ++i) img.valid[i] = img.range[i] != 0;
  writeRangeImage(dir + "/s.pgm", img);
  RangeReadOptions ro;
  ro.intensity_beside_pgm = true;
  EXPECT_FALSE(readRangeImage(dir + "/s.pgm", ro).hasIntensity());  // no file beside it: none
  RangeImage inten(2, 3);
  inten.range = {10, 20, 30, 40, 50, 60};
  inten.valid.assign(6, 1);
  writeRangeImage(intensityPgmBeside(dir + "/s.pgm"), inten, RangeWriteOptions{std::nullopt});
  EXPECT_EQ(intensityPgmBeside(dir + "/s.pgm"), dir + "/s.intensity.pgm");
  const RangeImage back = readRangeImage(dir + "/s.pgm", ro);
  EXPECT_EQ(back.intensity, inten.range);
  EXPECT_EQ(back.range, img.range);
  EXPECT_FALSE(readRangeImage(dir + "/s.pgm").hasIntensity());  // only when asked for
  const auto j = nlohmann::json::parse(describeFile(dir + "/s.pgm", ro));
  EXPECT_EQ(j["has_intensity"], true);
  EXPECT_EQ(j["intensity_file"], dir + "/s.intensity.pgm");
  RangeImage wrong(3, 2);
  wrong.range.assign(6, 1);
  wrong.valid.assign(6, 1);
  writeRangeImage(dir + "/s.intensity.pgm", wrong, RangeWriteOptions{std::nullopt});
  expectError<FormatError>([&] { readRangeImage(dir + "/s.pgm", ro); }, {"s.intensity.pgm", "3x2", "2x3"});
}

}  // namespace
}  // namespace rangenav
