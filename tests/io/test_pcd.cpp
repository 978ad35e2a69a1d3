// PCD range images (every numeric type, every encoding), calibrated clouds and ground truth:
// bit-exact round trips, reads back through PCL itself, and one specific error per malformed file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <random>

#include "core/Error.hpp"
#include "io/CloudIO.hpp"
#include "io/RangeIO.hpp"
#include "tests/io/IoTestUtil.hpp"

namespace rangenav {
namespace {

using namespace test;  // tests/io/IoTestUtil.hpp

const SampleType kAllTypes[] = {SampleType::U8,  SampleType::I8,  SampleType::U16, SampleType::I16,
                                SampleType::U32, SampleType::I32, SampleType::F32, SampleType::F64};
const PcdEncoding kAllEncodings[] = {PcdEncoding::Ascii, PcdEncoding::Binary, PcdEncoding::BinaryCompressed};

bool isFloatType(SampleType t) { return t == SampleType::F32 || t == SampleType::F64; }

/// A value of type t drawn from the whole range of the type (never 0 for integer types, which
/// is the default invalid_value).
double randomSample(SampleType t, std::mt19937_64& rng) {
  auto ints = [&](long long lo, long long hi) {
    long long v = 0;
    while (v == 0) v = std::uniform_int_distribution<long long>(lo, hi)(rng);
    return static_cast<double>(v);
  };
  switch (t) {
    case SampleType::U8: return ints(0, 255);
    case SampleType::I8: return ints(-128, 127);
    case SampleType::U16: return ints(0, 65535);
    case SampleType::I16: return ints(-32768, 32767);
    case SampleType::U32: return ints(0, 4294967295LL);
    case SampleType::I32: return ints(-2147483648LL, 2147483647LL);
    case SampleType::F32: return static_cast<float>(std::uniform_real_distribution<double>(-1e4, 1e4)(rng));
    case SampleType::F64: return std::uniform_real_distribution<double>(-1e6, 1e6)(rng);
  }
  return 0;
}

/// Seeded image of range type rt and intensity type it; invalid pixels hold 0 (integer types)
/// or NaN (float types), which is what the reader reports for them.
RangeImage randomImage(int rows, int cols, SampleType rt, SampleType it, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::bernoulli_distribution invalid(0.25);
  RangeImage img(rows, cols);
  img.range_type = rt;
  img.intensity_type = it;
  img.intensity.resize(img.size());
  for (std::size_t i = 0; i < img.size(); ++i) {
    img.valid[i] = (i == 0 || (i != 1 && invalid(rng))) ? 0 : 1;
    img.range[i] = img.valid[i] ? randomSample(rt, rng)
                                : (isFloatType(rt) ? std::numeric_limits<double>::quiet_NaN() : 0.0);
    img.intensity[i] = randomSample(it, rng);
  }
  return img;
}

OrganizedCloud randomCloud(int rows, int cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> coord(-5.f, 5.f), intensity(0.f, 4000.f);
  std::bernoulli_distribution invalid(0.3);
  OrganizedCloud c;
  c.rows = rows;
  c.cols = cols;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < rows * cols; ++i) {
    const bool bad = i == 0 || (i != 1 && invalid(rng));
    c.points.push_back(bad ? CloudPoint{nan, nan, nan, intensity(rng)}
                           : CloudPoint{coord(rng), coord(rng), coord(rng), intensity(rng)});
  }
  return c;
}

bool sameFloatBits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

std::string pcdHeader(const std::string& fields, const std::string& size, const std::string& type, int width,
                      int height, const std::string& data, long long points = -1) {
  return "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS " + fields + "\nSIZE " + size +
         "\nTYPE " + type + "\nCOUNT" + std::string([&] {
           std::string s;
           for (char c : size)
             if (c != ' ') s += " 1";
           return s;
         }()) +
         "\nWIDTH " + std::to_string(width) + "\nHEIGHT " + std::to_string(height) +
         "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(points < 0 ? 1LL * width * height : points) +
         "\nDATA " + data + "\n";
}

// ---------------------------------------------------------------- range PCD

TEST(RangePcd, EveryTypeAndEncodingRoundTripsBitExactly) {
  const std::string dir = testDir();
  unsigned seed = 100;
  for (std::size_t k = 0; k < 8; ++k) {
    const SampleType rt = kAllTypes[k];
    const SampleType it = kAllTypes[(k + 3) % 8];
    for (PcdEncoding enc : kAllEncodings) {
      SCOPED_TRACE("range " + toString(rt) + ", intensity " + toString(it) + ", " + toString(enc));
      const RangeImage img = randomImage(5, 7, rt, it, ++seed);
      const std::string a = dir + "/a_" + toString(rt) + "_" + toString(enc) + ".pcd";
      const std::string b = dir + "/b_" + toString(rt) + "_" + toString(enc) + ".pcd";
      RangeWriteOptions opts;
      opts.encoding = enc;
      writeRangePcd(a, img, opts);

      // PCL itself sees an organized cloud with the right field types.
      pcl::PCLPointCloud2 blob;
      ASSERT_EQ(pcl::io::loadPCDFile(a, blob), 0);
      EXPECT_EQ(blob.width, 7u);
      EXPECT_EQ(blob.height, 5u);
      ASSERT_EQ(blob.fields.size(), 2u);
      EXPECT_EQ(blob.fields[0].name, "range");
      EXPECT_EQ(blob.fields[1].name, "intensity");
      EXPECT_EQ(pcl::getFieldSize(blob.fields[0].datatype), sampleSize(rt));
      EXPECT_EQ(pcl::getFieldType(blob.fields[0].datatype), pcdTypeLetter(rt));
      EXPECT_EQ(pcl::getFieldType(blob.fields[1].datatype), pcdTypeLetter(it));

      // Same bytes as PCL's own file writers give for that cloud (they may append zero padding);
      // binary_compressed: our LZF encoder's output differs, what it decodes to is compared in
      // test_pcd_compressed.cpp.
      if (enc == PcdEncoding::Binary) {
        const std::string c = dir + "/pcl_" + toString(rt) + "_" + toString(enc) + ".pcd";
        pcl::PCDWriter writer;
        ASSERT_EQ(enc == PcdEncoding::Binary ? writer.writeBinary(c, blob) : writer.writeBinaryCompressed(c, blob), 0);
        const std::string ours = readBytes(a), theirs = readBytes(c);
        ASSERT_GE(theirs.size(), ours.size());
        EXPECT_EQ(theirs.substr(0, ours.size()), ours);
        EXPECT_EQ(theirs.find_first_not_of('\0', ours.size()), std::string::npos);
      }

      const RangeImage back = readRangePcd(a);
      expectSameImage(img, back);
      EXPECT_EQ(back.range_type, rt);
      EXPECT_EQ(back.intensity_type, it);
      writeRangePcd(b, back, opts);
      EXPECT_EQ(readBytes(a), readBytes(b));
    }
  }
}

TEST(RangePcd, ReadsHandWrittenAsciiAndBinary) {
  const std::string dir = testDir();
  writeBytes(dir + "/a.pcd", pcdHeader("range intensity", "2 4", "U F", 3, 2, "ascii") +
                                 "10 0.5\n0 1\n4095 2\n\n7 3\n8 4\n9 5\n");
  const RangeImage a = readRangePcd(dir + "/a.pcd");
  ASSERT_EQ(a.rows, 2);
  ASSERT_EQ(a.cols, 3);
  EXPECT_EQ(a.range, (std::vector<double>{10, 0, 4095, 7, 8, 9}));
  EXPECT_EQ(a.valid, (std::vector<std::uint8_t>{1, 0, 1, 1, 1, 1}));
  EXPECT_EQ(a.intensity, (std::vector<double>{0.5, 1, 2, 3, 4, 5}));
  EXPECT_EQ(a.range_type, SampleType::U16);
  EXPECT_EQ(a.intensity_type, SampleType::F32);

  // A header without the leading comment is still recognised by content.
  const std::string bare = readBytes(dir + "/a.pcd");
  writeBytes(dir + "/bare.pgm", bare.substr(bare.find("VERSION")));
  EXPECT_EQ(detectRangeFormat(dir + "/bare.pgm"), RangeFormat::Pcd);
  EXPECT_EQ(readRangeImage(dir + "/bare.pgm").range, a.range);

  // Binary, signed 16 bit, little-endian, no intensity; invalid_value -1.
  std::string bin = pcdHeader("range", "2", "I", 2, 2, "binary");
  for (std::int16_t v : {std::int16_t{-1}, std::int16_t{300}, std::int16_t{-300}, std::int16_t{0}}) {
    bin += static_cast<char>(static_cast<std::uint16_t>(v) & 0xff);
    bin += static_cast<char>(static_cast<std::uint16_t>(v) >> 8);
  }
  writeBytes(dir + "/b.pcd", bin);
  RangeReadOptions opts;
  opts.invalid_value = -1;
  const RangeImage b = readRangePcd(dir + "/b.pcd", opts);
  EXPECT_EQ(b.range, (std::vector<double>{-1, 300, -300, 0}));
  EXPECT_EQ(b.valid, (std::vector<std::uint8_t>{0, 1, 1, 1}));
  EXPECT_FALSE(b.hasIntensity());
  EXPECT_EQ(b.range_type, SampleType::I16);
}

TEST(RangePcd, MalformedFilesAreFormatErrorsNamingTheFile) {
  const std::string dir = testDir();
  auto check = [&](const std::string& name, const std::string& bytes, std::vector<std::string> parts) {
    SCOPED_TRACE(name);
    const std::string path = dir + "/" + name;
    writeBytes(path, bytes);
    parts.push_back(path);
    expectError<FormatError>([&] { readRangePcd(path); }, parts);
  };
  const std::string six = "1 1\n2 2\n3 3\n4 4\n5 5\n6 6\n";
  check("points.pcd", pcdHeader("range intensity", "2 4", "U F", 3, 2, "ascii", 5) + six, {"POINTS 5", "= 6"});
  check("unorganized.pcd", pcdHeader("range intensity", "2 4", "U F", 6, 1, "ascii") + six, {"unorganized"});
  check("nan_int.pcd", pcdHeader("range intensity", "2 4", "U F", 3, 2, "ascii") + "nan 1\n" + six.substr(4),
        {":12:", "expected an integer", "'nan'"});
  check("neg_u.pcd", pcdHeader("range intensity", "2 4", "U F", 3, 2, "ascii") + "-4 1\n" + six.substr(4),
        {":12:", "-4", "[0, 65535]"});
  check("tokens.pcd", pcdHeader("range intensity", "2 4", "U F", 3, 2, "ascii") + "1\n" + six.substr(4),
        {":12:", "expected 2 values"});
  check("short_ascii.pcd", pcdHeader("range intensity", "2 4", "U F", 3, 2, "ascii") + six.substr(4),
        {"truncated ASCII data", "expected 6 points, found 5"});
  check("long_ascii.pcd", pcdHeader("range intensity", "2 4", "U F", 3, 2, "ascii") + six + "7 7\n",
        {":18:", "more data lines"});
  check("nodata.pcd", "# .PCD v0.7\nVERSION 0.7\nFIELDS range\nSIZE 2\nTYPE U\nWIDTH 1\nHEIGHT 1\nPOINTS 1\n",
        {"no DATA line"});
  check("int64.pcd", pcdHeader("range", "8", "I", 1, 1, "ascii") + "5\n", {"unsupported field type 'I' of size 8"});
  check("keyword.pcd", "VERSION 0.7\nFIELDS range\nBOGUS 1\n", {":3:", "'BOGUS'"});
  check("absurd.pcd", pcdHeader("range", "2", "U", 100000000, 100000000, "binary"), {"out of range"});
  check("cloud.pcd", pcdHeader("x y z", "4 4 4", "F F F", 1, 1, "ascii") + "1 2 3\n", {"no 'range' field", "x y z"});
  check("empty.pcd", "", {"empty file"});

  // Damaged copies of files we wrote.
  RangeImage img = randomImage(4, 5, SampleType::U16, SampleType::F32, 7);
  RangeWriteOptions binary;
  binary.encoding = PcdEncoding::Binary;
  writeRangePcd(dir + "/good_bin.pcd", img, binary);
  writeRangePcd(dir + "/good_cmp.pcd", img);
  const std::string bin = readBytes(dir + "/good_bin.pcd");
  const std::string cmp = readBytes(dir + "/good_cmp.pcd");
  check("trunc_bin.pcd", bin.substr(0, bin.size() - 3), {"truncated binary data", "expected 120 bytes", "found 117"});
  check("trunc_cmp.pcd", cmp.substr(0, cmp.size() - 3), {"truncated binary_compressed data"});
  std::string lie = cmp;  // the header claims a far larger cloud than the compressed block holds
  lie.replace(lie.find("WIDTH 5"), 7, "WIDTH 50000");
  lie.replace(lie.find("POINTS 20"), 9, "POINTS 200000");
  check("lie_cmp.pcd", lie, {"uncompressed bytes", "needs 1200000"});
  std::string lie_bin = bin;
  lie_bin.replace(lie_bin.find("HEIGHT 4"), 8, "HEIGHT 8");
  lie_bin.replace(lie_bin.find("POINTS 20"), 9, "POINTS 40");
  check("lie_bin.pcd", lie_bin, {"truncated binary data", "expected 240 bytes"});
  std::string garbage = cmp;  // sizes intact, LZF block destroyed: PCL's own check fails
  const std::size_t data = garbage.find("DATA binary_compressed\n") + 23 + 8;
  for (std::size_t i = data; i < garbage.size(); ++i) garbage[i] = '\xff';
  check("garbage_cmp.pcd", garbage, {"PCL could not read"});
}

// Found by fuzz_pcd (fuzz/corpus/fuzz_pcd/crash-pcl-data-line.pcd, crash-pcl-columns-overflow.pcd):
// PCL's header loop reads on past the DATA line into the body. A binary body whose first bytes
// were "DATA" alone made pcl::PCDReader throw std::out_of_range (the CLI: "internal error"); one
// spelling "COLUMNS ..." redefined the fields, and PCL copied more bytes than the file held (an
// ASan heap-buffer-overflow). Binary data is data: both files read back with their bytes.
TEST(RangePcd, BinaryBodyThatSpellsHeaderKeywordsIsReadAsData) {
  const std::string dir = testDir();
  for (const std::string& start : {std::string("DATA"), std::string("COLUMNS a b c d e f g h\n"),
                                  std::string("FIELDS x y\nSIZE 8 8\n")}) {
    SCOPED_TRACE(start);
    // 4x3 float ranges: 48 body bytes beginning with `start`, the rest 0x02.
    std::string body = start;
    body.append(4 * 12 - body.size(), '\x02');
    writeBytes(dir + "/range.pcd", pcdHeader("range", "4", "F", 4, 3, "binary") + body);
    const RangeImage im = readRangePcd(dir + "/range.pcd");
    ASSERT_EQ(im.size(), 12u);
    for (std::size_t i = 0; i < 12; ++i) {
      float v = 0;
      std::memcpy(&v, body.data() + 4 * i, 4);
      if (std::isnan(v)) {
        EXPECT_FALSE(im.valid[i]) << i;
      } else {
        EXPECT_EQ(im.range[i], static_cast<double>(v)) << i;
      }
    }
    // A cloud of x y z label, 3x2 points.
    body = start;
    body.append(6 * 16 - body.size(), '\x01');
    writeBytes(dir + "/cloud.pcd", pcdHeader("x y z label", "4 4 4 4", "F F F U", 3, 2, "binary") + body);
    const OrganizedCloud c = readCloudPcd(dir + "/cloud.pcd");
    ASSERT_EQ(c.points.size(), 6u);
    float x0 = 0;
    std::memcpy(&x0, body.data(), 4);
    EXPECT_TRUE(sameFloatBits(c.points[0].x, x0));
  }
}

// Found by fuzz_pcd (fuzz/corpus/fuzz_pcd/crash-pcl-header-given-twice.pcd): a header whose
// FIELDS, SIZE, TYPE and COUNT came a second time after POINTS. The first block said 48 bytes a
// point, the second 20. Our checks and PCL's field layout took the last lines, but PCL sizes its
// data buffer at the POINTS line. So it copied 6 x 48 bytes from a body of 6 x 20: an ASan
// heap-buffer-overflow. Each keyword may now be given once.
TEST(RangePcd, HeaderKeywordsGivenTwiceAreFormatErrors) {
  const std::string dir = testDir();
  const std::string twice = "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 9 1\n"
                            "WIDTH 3\nHEIGHT 2\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 6\n # a comment\n"
                            "FIELDS x y z range\nSIZE 4 4 4 4\nTYPE F F U F\nCOUNT 2 1 1 1\nDATA binary\n" +
                            std::string(6 * 20, '\x01');
  writeBytes(dir + "/twice.pcd", twice);
  expectError<FormatError>([&] { readCloudPcd(dir + "/twice.pcd"); },
                           {dir + "/twice.pcd:12", "FIELDS given twice", "first on line 3", "each keyword once"});
  expectError<FormatError>([&] { readRangePcd(dir + "/twice.pcd"); }, {dir + "/twice.pcd:12", "FIELDS given twice"});
  // Every keyword, repeated just before DATA, in a file that is valid without the repeat.
  const std::string good = pcdHeader("x y z label", "4 4 4 4", "F F F U", 3, 2, "binary");
  const std::string body(6 * 16, '\x01');
  writeBytes(dir + "/good.pcd", good + body);
  EXPECT_EQ(readCloudPcd(dir + "/good.pcd").points.size(), 6u);
  const std::size_t data_line = good.find("DATA ");
  for (const char* text : {"VERSION 0.7", "FIELDS x y z label", "SIZE 4 4 4 4", "TYPE F F F U", "COUNT 1 1 1 1",
                                  "WIDTH 3", "HEIGHT 2", "VIEWPOINT 0 0 0 1 0 0 0", "POINTS 6"}) {
    const std::string line = text;
    SCOPED_TRACE(line);
    const std::string key = line.substr(0, line.find(' '));
    const std::string bytes = good.substr(0, data_line) + line + "\n" + good.substr(data_line) + body;
    writeBytes(dir + "/again.pcd", bytes);
    expectError<FormatError>([&] { readCloudPcd(dir + "/again.pcd"); }, {dir + "/again.pcd:11", key + " given twice"});
  }
}

TEST(RangePcd, WriterRejectsValuesTheTypeCannotHold) {
  const std::string dir = testDir();
  auto attempt = [&](RangeImage img, const std::vector<std::string>& parts, RangeWriteOptions opts = {}) {
    expectError<FormatError>([&] { writeRangePcd(dir + "/w.pcd", img, opts); }, parts);
    EXPECT_FALSE(test::exists(dir + "/w.pcd"));
    EXPECT_TRUE(test::entriesContaining(dir, ".tmp.").empty());
  };
  RangeImage img = randomImage(3, 4, SampleType::U16, SampleType::F32, 9);
  img.range[5] = std::numeric_limits<double>::quiet_NaN();
  attempt(img, {dir + "/w.pcd", "(row 1, col 1)", "NaN"});
  img.range_type = SampleType::U8;
  for (auto& v : img.range) v = std::min(v, 255.0);
  img.range[5] = 300;
  attempt(img, {"(row 1, col 1)", "300", "[0, 255]"});
  img.range[5] = 3;
  RangeWriteOptions none;
  none.invalid_value = std::nullopt;
  attempt(img, {"(row 0, col 0)", "no invalid_value"}, none);
  img.intensity_type = SampleType::U16;
  for (std::size_t i = 0; i < img.size(); ++i) img.intensity[i] = static_cast<double>(i);
  img.intensity[6] = std::numeric_limits<double>::quiet_NaN();
  attempt(img, {"(row 1, col 2)", "intensity", "NaN"});
  RangeImage f = randomImage(3, 4, SampleType::F32, SampleType::F32, 10);
  f.valid[7] = 1;
  f.range[7] = std::numeric_limits<double>::infinity();
  attempt(f, {"(row 1, col 3)", "inf"});
  f.range[7] = 1e300;
  attempt(f, {"(row 1, col 3)", "does not fit type F4"});
  RangeImage one_row = randomImage(1, 4, SampleType::U16, SampleType::F32, 11);
  expectError<InputError>([&] { writeRangePcd(dir + "/w.pcd", one_row); }, {"1-row"});
}

// ---------------------------------------------------------------- clouds and truth

TEST(CloudPcd, EveryEncodingReadsBackThroughPclBitExactly) {
  const std::string dir = testDir();
  const OrganizedCloud cloud = randomCloud(6, 4, 51);
  for (PcdEncoding enc : kAllEncodings) {
    SCOPED_TRACE(toString(enc));
    const std::string a = dir + "/a_" + toString(enc) + ".pcd";
    writeCloudPcd(a, cloud, enc);
    pcl::PointCloud<pcl::PointXYZI> pc;
    ASSERT_EQ(pcl::io::loadPCDFile(a, pc), 0);
    EXPECT_EQ(pc.width, 4u);
    EXPECT_EQ(pc.height, 6u);
    EXPECT_FALSE(pc.is_dense);
    ASSERT_EQ(pc.size(), cloud.size());
    for (std::size_t i = 0; i < pc.size(); ++i) {
      EXPECT_TRUE(sameFloatBits(pc[i].x, cloud.points[i].x)) << i;
      EXPECT_TRUE(sameFloatBits(pc[i].y, cloud.points[i].y)) << i;
      EXPECT_TRUE(sameFloatBits(pc[i].z, cloud.points[i].z)) << i;
      EXPECT_TRUE(sameFloatBits(pc[i].intensity, cloud.points[i].intensity)) << i;
    }
    const OrganizedCloud back = readCloudPcd(a);
    EXPECT_EQ(back.rows, 6);
    EXPECT_EQ(back.cols, 4);
    ASSERT_EQ(back.size(), cloud.size());
    EXPECT_EQ(std::memcmp(back.points.data(), cloud.points.data(), cloud.size() * sizeof(CloudPoint)), 0);
    const std::string b = dir + "/b_" + toString(enc) + ".pcd";
    writeCloudPcd(b, back, enc);
    EXPECT_EQ(readBytes(a), readBytes(b));
  }
}

TEST(CloudPcd, ReadsAnyNumericXyzAndMissingIntensityIsNan) {
  const std::string dir = testDir();
  writeBytes(dir + "/d.pcd", pcdHeader("x y z", "8 8 2", "F F I", 2, 1, "ascii") + "0.25 -1.5 3\n1e-3 2 -7\n");
  const OrganizedCloud c = readCloudPcd(dir + "/d.pcd");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.rows, 1);
  EXPECT_FLOAT_EQ(c.points[0].x, 0.25f);
  EXPECT_FLOAT_EQ(c.points[0].y, -1.5f);
  EXPECT_FLOAT_EQ(c.points[1].x, 1e-3f);
  EXPECT_FLOAT_EQ(c.points[1].z, -7.f);
  EXPECT_TRUE(std::isnan(c.points[0].intensity));
  EXPECT_TRUE(std::isnan(c.points[1].intensity));

  writeBytes(dir + "/r.pcd", pcdHeader("range", "2", "U", 1, 1, "ascii") + "5\n");
  expectError<FormatError>([&] { readCloudPcd(dir + "/r.pcd"); }, {dir + "/r.pcd", "no 'x' field"});
  expectError<InputError>([&] { readCloudPcd(dir + "/missing.pcd"); }, {"no such file"});
  OrganizedCloud bad = randomCloud(2, 2, 1);
  bad.points.pop_back();
  expectError<InputError>([&] { writeCloudPcd(dir + "/bad.pcd", bad); }, {dir + "/bad.pcd", "3 points"});
  EXPECT_FALSE(test::exists(dir + "/bad.pcd"));
}

TEST(TruthPcd, LabelsAndPointsReadBackThroughPcl) {
  const std::string dir = testDir();
  const OrganizedCloud xyz = randomCloud(5, 3, 61);
  std::vector<std::uint32_t> label(xyz.size());
  std::mt19937 rng(62);
  for (auto& l : label) l = static_cast<std::uint32_t>(rng());
  for (PcdEncoding enc : kAllEncodings) {
    SCOPED_TRACE(toString(enc));
    const std::string path = dir + "/t_" + toString(enc) + ".pcd";
    writeTruthPcd(path, xyz, label, enc);
    pcl::PointCloud<pcl::PointXYZL> pc;
    ASSERT_EQ(pcl::io::loadPCDFile(path, pc), 0);
    EXPECT_EQ(pc.width, 3u);
    EXPECT_EQ(pc.height, 5u);
    ASSERT_EQ(pc.size(), xyz.size());
    for (std::size_t i = 0; i < pc.size(); ++i) {
      EXPECT_EQ(pc[i].label, label[i]) << i;
      EXPECT_TRUE(sameFloatBits(pc[i].x, xyz.points[i].x)) << i;
      EXPECT_TRUE(sameFloatBits(pc[i].z, xyz.points[i].z)) << i;
    }
  }
  label.pop_back();
  expectError<InputError>([&] { writeTruthPcd(dir + "/bad.pcd", xyz, label); }, {"14 labels for 15 points"});
}

TEST(Describe, CloudBoundingBoxMatchesAnIndependentScan) {
  const std::string dir = testDir();
  const OrganizedCloud cloud = randomCloud(7, 6, 71);
  float lo[3] = {1e9f, 1e9f, 1e9f}, hi[3] = {-1e9f, -1e9f, -1e9f};
  std::size_t finite = 0;
  for (const auto& p : cloud.points) {
    if (std::isnan(p.x)) continue;
    ++finite;
    const float v[3] = {p.x, p.y, p.z};
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], v[k]);
      hi[k] = std::max(hi[k], v[k]);
    }
  }
  writeCloudPcd(dir + "/c.range", cloud, PcdEncoding::Binary);  // content, not the name, decides
  const auto j = nlohmann::json::parse(describeFile(dir + "/c.range"));
  EXPECT_EQ(j.at("kind"), "cloud");
  EXPECT_EQ(j.at("format"), "pcd");
  EXPECT_EQ(j.at("encoding"), "binary");
  EXPECT_EQ(j.at("rows"), 7);
  EXPECT_EQ(j.at("cols"), 6);
  EXPECT_EQ(j.at("valid_pixels").get<std::size_t>(), finite);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(j.at("bounding_box").at("min").at(k).get<float>(), lo[k]);
    EXPECT_EQ(j.at("bounding_box").at("max").at(k).get<float>(), hi[k]);
  }

  const RangeImage img = randomImage(3, 3, SampleType::F32, SampleType::U16, 72);
  writeRangePcd(dir + "/r.pcd", img);
  const auto r = nlohmann::json::parse(describeFile(dir + "/r.pcd"));
  EXPECT_EQ(r.at("kind"), "range image");
  EXPECT_EQ(r.at("range_type"), "F4");
  EXPECT_EQ(r.at("valid_pixels").get<std::size_t>(), img.validCount());

  writeBytes(dir + "/n.pcd", pcdHeader("a b", "4 4", "F F", 1, 1, "ascii") + "1 2\n");
  expectError<FormatError>([&] { describeFile(dir + "/n.pcd"); }, {dir + "/n.pcd", "neither"});
}

}  // namespace
}  // namespace rangenav
