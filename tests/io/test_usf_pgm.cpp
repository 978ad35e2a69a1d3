// USF and PGM range images: bit-exact round trips, an independent encoding of the bytes,
// content detection, and one specific error per malformed input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "core/Error.hpp"
#include "io/CloudIO.hpp"
#include "io/RangeIO.hpp"
#include "tests/io/IoTestUtil.hpp"

namespace rangenav {
namespace {

using namespace test;  // tests/io/IoTestUtil.hpp

/// Seeded image: ranges in [1, max_range], about 1 in 5 pixels invalid (stored as 0).
RangeImage randomImage(int rows, int cols, int max_range, bool with_intensity, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> range(1, max_range);
  std::uniform_int_distribution<int> intensity(0, (1 << 20) - 1);
  std::bernoulli_distribution invalid(0.2);
  RangeImage img(rows, cols);
  if (with_intensity) img.intensity.resize(img.size());
  for (std::size_t i = 0; i < img.size(); ++i) {
    img.valid[i] = invalid(rng) ? 0 : 1;
    img.range[i] = img.valid[i] ? range(rng) : 0.0;
    if (with_intensity) img.intensity[i] = intensity(rng);
  }
  img.valid[0] = 0;  // at least one invalid and one valid pixel
  img.range[0] = 0.0;
  img.valid[1] = 1;
  img.range[1] = max_range;
  return img;
}

/// USF bytes built independently of the writer: 10 header lines, an empty line, big-endian words.
std::string usfBytes(int rows, int cols, const std::vector<std::uint32_t>& words) {
  std::string s = "rows: " + std::to_string(rows) + "\ncols: " + std::to_string(cols) + "\n";
  for (int i = 3; i <= 10; ++i) s += "free text line " + std::to_string(i) + "\n";
  s += "\n";
  for (std::uint32_t w : words) {
    s += static_cast<char>((w >> 24) & 0xff);
    s += static_cast<char>((w >> 16) & 0xff);
    s += static_cast<char>((w >> 8) & 0xff);
    s += static_cast<char>(w & 0xff);
  }
  return s;
}

// ---------------------------------------------------------------- USF

TEST(Usf, RoundTripIsBitExact) {
  const std::string dir = testDir();
  const RangeImage img = randomImage(9, 7, 4095, true, 11);
  writeUsf(dir + "/a.range", img);
  const RangeImage back = readUsf(dir + "/a.range");
  expectSameImage(img, back);
  // Our file -> read -> write: the same bytes.
  writeUsf(dir + "/b.range", back);
  EXPECT_EQ(readBytes(dir + "/a.range"), readBytes(dir + "/b.range"));
}

TEST(Usf, WithoutIntensityWritesZeroHighBits) {
  const std::string dir = testDir();
  const RangeImage img = randomImage(4, 6, 4095, false, 12);
  writeUsf(dir + "/a.usf", img);
  const RangeImage back = readUsf(dir + "/a.usf");
  EXPECT_TRUE(test::sameBits(back.range, img.range));
  EXPECT_EQ(back.valid, img.valid);
  ASSERT_EQ(back.intensity.size(), img.size());
  for (double v : back.intensity) EXPECT_EQ(v, 0.0);
}

TEST(Usf, DecodesWordsAsRangeLow12BitsAndIntensityHighBits) {
  const std::string dir = testDir();
  std::mt19937 rng(5);
  std::vector<std::uint32_t> words(3 * 4);
  for (auto& w : words) w = static_cast<std::uint32_t>(rng());
  words[2] = 0xABCDE000u;  // range 0 -> invalid by default
  writeBytes(dir + "/foreign.range", usfBytes(3, 4, words));
  const RangeImage img = readUsf(dir + "/foreign.range");
  ASSERT_EQ(img.rows, 3);
  ASSERT_EQ(img.cols, 4);
  for (std::size_t i = 0; i < words.size(); ++i) {
    EXPECT_EQ(img.range[i], static_cast<double>(words[i] % 4096)) << i;
    EXPECT_EQ(img.intensity[i], static_cast<double>(words[i] / 4096)) << i;
    EXPECT_EQ(img.valid[i], words[i] % 4096 == 0 ? 0 : 1) << i;
  }
  // Writing it again reproduces the pixel words exactly (the header is ours).
  writeUsf(dir + "/ours.range", img);
  const std::string ours = readBytes(dir + "/ours.range");
  const std::string theirs = readBytes(dir + "/foreign.range");
  ASSERT_GE(ours.size(), 48u);
  EXPECT_EQ(ours.substr(ours.size() - 48), theirs.substr(theirs.size() - 48));
  // invalid_value = nullopt: every pixel valid.
  RangeReadOptions all_valid;
  all_valid.invalid_value = std::nullopt;
  EXPECT_EQ(readUsf(dir + "/foreign.range", all_valid).validCount(), words.size());
}

TEST(Usf, HeaderHasTenLinesAndAnEmptyLine) {
  const std::string dir = testDir();
  writeUsf(dir + "/a.range", randomImage(2, 3, 100, false, 1));
  const std::string bytes = readBytes(dir + "/a.range");
  std::size_t pos = 0;
  for (int i = 0; i < 11; ++i) {
    pos = bytes.find('\n', pos);
    ASSERT_NE(pos, std::string::npos);
    ++pos;
  }
  EXPECT_EQ(bytes.substr(0, 18), "rows: 2\ncols: 3\nra");
  EXPECT_EQ(bytes[pos - 2], '\n');  // line 11 is empty
  EXPECT_EQ(bytes.size() - pos, 2u * 3u * 4u);
}

TEST(Usf, MalformedFilesAreFormatErrorsNamingTheFile) {
  const std::string dir = testDir();
  const std::vector<std::uint32_t> words(6, 100);
  const std::string good = usfBytes(2, 3, words);
  auto check = [&](const std::string& name, const std::string& bytes, std::vector<std::string> parts) {
    SCOPED_TRACE(name);
    const std::string path = dir + "/" + name;
    writeBytes(path, bytes);
    parts.push_back(path);
    expectError<FormatError>([&] { readUsf(path); }, parts);
  };
  check("truncated.range", good.substr(0, good.size() - 5), {"truncated", "expected 24 bytes", "found 19"});
  check("trailing.range", good + "xyz", {"3 bytes of trailing garbage"});
  check("norows.range", "cols: 3\n" + good.substr(good.find('\n') + 1), {":1:", "rows:"});
  check("badcols.range", "rows: 2\ncols: three\n" + good.substr(good.find("free")), {":2:", "integer"});
  check("zero.range", usfBytes(0, 3, {}), {"rows 0 is out of range"});
  check("huge.range", usfBytes(2, 3, words).replace(6, 1, "99999999999"), {"out of range"});
  // A header claiming a huge image fails on the size check, before anything is allocated.
  // A header past the pixel limit is refused before anything is read (docs/limits.md).
  check("claims_huge.range", usfBytes(65536, 65536, words), {"rows x cols", "4294967296 pixels", "more than the limit"});
  // Within the limit but larger than the file: truncated.
  check("claims_big.range", usfBytes(4096, 4096, words), {"truncated", "expected 67108864 bytes", "found 24"});
  std::string no_empty = good;
  no_empty.insert(no_empty.find("line 10\n") + 8, "x");
  check("noempty.range", no_empty, {":11:", "empty line"});
  check("short.range", "rows: 2\ncols: 3\n", {"not ended by a newline"});
  check("empty.range", "", {"empty file"});
}

TEST(Usf, WriterRejectsValuesItCannotStoreAndLeavesNoFile) {
  const std::string dir = testDir();
  auto expectNoFile = [&](const std::string& path) {
    EXPECT_FALSE(test::exists(path)) << path;
    EXPECT_TRUE(test::entriesContaining(dir, ".tmp.").empty()) << "temporary file left behind";
  };
  RangeImage img = randomImage(3, 3, 4095, true, 3);
  img.valid[4] = 1;
  img.range[4] = 5000;
  expectError<FormatError>([&] { writeUsf(dir + "/big.range", img); }, {dir + "/big.range", "(row 1, col 1)", "5000", "[0, 4095]"});
  expectNoFile(dir + "/big.range");

  img.range[4] = 12.5;
  expectError<FormatError>([&] { writeUsf(dir + "/frac.range", img); }, {"(row 1, col 1)", "12.5"});
  img.range[4] = std::numeric_limits<double>::quiet_NaN();
  expectError<FormatError>([&] { writeUsf(dir + "/nan.range", img); }, {"(row 1, col 1)", "NaN"});
  img.range[4] = 0;  // valid pixel equal to invalid_value would read back as invalid
  expectError<FormatError>([&] { writeUsf(dir + "/zero.range", img); }, {"(row 1, col 1)", "invalid_value"});
  img.range[4] = 7;
  img.intensity[5] = 1 << 20;
  expectError<FormatError>([&] { writeUsf(dir + "/int.range", img); }, {"(row 1, col 2)", "intensity", "2^20"});
  img.intensity[5] = 0;
  RangeWriteOptions no_invalid;
  no_invalid.invalid_value = std::nullopt;
  expectError<FormatError>([&] { writeUsf(dir + "/noinv.range", img, no_invalid); }, {"(row 0, col 0)", "invalid"});
  expectNoFile(dir + "/int.range");
  expectNoFile(dir + "/noinv.range");
  // The same image is fine once the bad values are gone.
  writeUsf(dir + "/ok.range", img);
  EXPECT_TRUE(test::exists(dir + "/ok.range"));
}

TEST(Usf, MissingFileAndDirectoryAreInputErrors) {
  const std::string dir = testDir();
  expectError<InputError>([&] { readUsf(dir + "/nope.range"); }, {dir + "/nope.range", "no such file"});
  expectError<InputError>([&] { readUsf(dir); }, {dir, "directory"});
  expectError<InputError>([&] { readRangeImage(dir); }, {dir, "directory"});
  expectError<InputError>([&] { detectRangeFormat(dir + "/nope.pgm"); }, {"no such file"});
}

// ---------------------------------------------------------------- PGM

TEST(Pgm, SixteenBitRoundTripIsBitExact) {
  const std::string dir = testDir();
  const RangeImage img = randomImage(8, 5, 65535, false, 21);
  writePgm(dir + "/a.pgm", img);
  const std::string bytes = readBytes(dir + "/a.pgm");
  EXPECT_EQ(bytes.substr(0, 13), "P5\n5 8\n65535\n");
  EXPECT_EQ(bytes.size(), 13u + 2u * 40u);
  // Independent check of the sample layout: big-endian 16 bit.
  const auto hi = static_cast<unsigned char>(bytes[13 + 2]), lo = static_cast<unsigned char>(bytes[13 + 3]);
  EXPECT_EQ(hi * 256u + lo, 65535u);  // pixel 1 holds max_range
  const RangeImage back = readPgm(dir + "/a.pgm");
  expectSameImage(img, back);
  EXPECT_EQ(back.range_type, SampleType::U16);
  writePgm(dir + "/b.pgm", back);
  EXPECT_EQ(bytes, readBytes(dir + "/b.pgm"));
}

TEST(Pgm, SmallValuesUseEightBitSamples) {
  const std::string dir = testDir();
  const RangeImage img = randomImage(3, 4, 255, false, 22);
  writePgm(dir + "/a.pgm", img);
  const std::string bytes = readBytes(dir + "/a.pgm");
  EXPECT_EQ(bytes.substr(0, 11), "P5\n4 3\n255\n");
  EXPECT_EQ(bytes.size(), 11u + 12u);
  const RangeImage back = readPgm(dir + "/a.pgm");
  expectSameImage(img, back);
  EXPECT_EQ(back.range_type, SampleType::U8);
  writePgm(dir + "/b.pgm", back);
  EXPECT_EQ(bytes, readBytes(dir + "/b.pgm"));
}

TEST(Pgm, ReadsCommentsAndAnyMaxval) {
  const std::string dir = testDir();
  // maxval 4095: two bytes per sample; comments between the tokens.
  std::string s = "P5 # a comment\n3 # width\n1\n# depth\n4095\n";
  const unsigned v[3] = {0, 4095, 258};
  for (unsigned x : v) {
    s += static_cast<char>(x >> 8);
    s += static_cast<char>(x & 0xff);
  }
  writeBytes(dir + "/c.pgm", s);
  const RangeImage img = readPgm(dir + "/c.pgm");
  ASSERT_EQ(img.rows, 1);
  ASSERT_EQ(img.cols, 3);
  EXPECT_EQ(img.range, (std::vector<double>{0, 4095, 258}));
  EXPECT_EQ(img.valid, (std::vector<std::uint8_t>{0, 1, 1}));
  // maxval 100: one byte per sample.
  writeBytes(dir + "/d.pgm", std::string("P5\n2 1\n100\n") + char(100) + char(7));
  EXPECT_EQ(readPgm(dir + "/d.pgm").range, (std::vector<double>{100, 7}));
}

TEST(Pgm, MalformedFilesAreFormatErrorsNamingTheFile) {
  const std::string dir = testDir();
  auto check = [&](const std::string& name, const std::string& bytes, std::vector<std::string> parts) {
    SCOPED_TRACE(name);
    const std::string path = dir + "/" + name;
    writeBytes(path, bytes);
    parts.push_back(path);
    expectError<FormatError>([&] { readPgm(path); }, parts);
  };
  const std::string data4(4, '\x01');
  check("magic.pgm", "P2\n2 2\n255\n" + data4, {"magic 'P5'"});
  check("above.pgm", std::string("P5\n2 1\n100\n") + char(7) + char(101), {"(row 0, col 1)", "101", "maxval 100"});
  check("above16.pgm", std::string("P5\n1 1\n1000\n") + char(0x03) + char(0xE9), {"1001", "maxval 1000"});
  check("truncated.pgm", "P5\n2 2\n65535\n" + data4 + "\x01", {"truncated", "expected 8 bytes", "found 5"});
  check("trailing.pgm", "P5\n2 2\n255\n" + data4 + "zz", {"2 bytes of trailing garbage"});
  check("claims_huge.pgm", "P5\n1048576 1048576\n65535\n" + data4, {"height x width", "more than the limit"});
  check("claims_big.pgm", "P5\n4096 4096\n65535\n" + data4, {"expected 33554432 bytes", "found 4"});
  check("maxval0.pgm", "P5\n2 2\n0\n" + data4, {"maxval 0"});
  check("maxval70000.pgm", "P5\n2 2\n70000\n" + data4, {"maxval 70000"});
  check("badwidth.pgm", "P5\nx 2\n255\n" + data4, {"the width"});
  check("zerosize.pgm", "P5\n0 2\n255\n", {"size 0x2"});
  check("nodata.pgm", "P5\n2 2\n255", {"truncated"});
  check("empty.pgm", "", {"empty file"});
}

TEST(Pgm, WriterRejectsValuesItCannotStore) {
  const std::string dir = testDir();
  RangeImage img = randomImage(2, 2, 1000, false, 4);
  img.range[3] = 70000;
  img.valid[3] = 1;
  expectError<FormatError>([&] { writePgm(dir + "/a.pgm", img); }, {dir + "/a.pgm", "(row 1, col 1)", "70000"});
  img.range[3] = -1;
  expectError<FormatError>([&] { writePgm(dir + "/a.pgm", img); }, {"(row 1, col 1)", "-1"});
  EXPECT_FALSE(test::exists(dir + "/a.pgm"));
  RangeWriteOptions bad;
  bad.invalid_value = 1e6;
  img.range[3] = 5;
  expectError<InputError>([&] { writePgm(dir + "/a.pgm", img, bad); }, {"invalid_value 1000000"});
}

// ---------------------------------------------------------------- detection, dispatch

TEST(Detect, UsesContentNotExtension) {
  const std::string dir = testDir();
  const RangeImage img = randomImage(4, 4, 4095, true, 31);
  writeUsf(dir + "/usf.pgm", img);
  writePgm(dir + "/pgm.pcd", img);
  writeRangePcd(dir + "/pcd.range", img);
  EXPECT_EQ(detectRangeFormat(dir + "/usf.pgm"), RangeFormat::Usf);
  EXPECT_EQ(detectRangeFormat(dir + "/pgm.pcd"), RangeFormat::Pgm);
  EXPECT_EQ(detectRangeFormat(dir + "/pcd.range"), RangeFormat::Pcd);
  expectSameImage(readRangeImage(dir + "/usf.pgm"), img);
  EXPECT_TRUE(test::sameBits(readRangeImage(dir + "/pgm.pcd").range, img.range));
  expectSameImage(readRangeImage(dir + "/pcd.range"), img);

  writeBytes(dir + "/junk.range", "hello world\n");
  expectError<FormatError>([&] { detectRangeFormat(dir + "/junk.range"); }, {dir + "/junk.range", "unknown format"});
  expectError<FormatError>([&] { readRangeImage(dir + "/junk.range"); }, {"unknown format"});
  writeBytes(dir + "/empty.pcd", "");
  expectError<FormatError>([&] { readRangeImage(dir + "/empty.pcd"); }, {dir + "/empty.pcd", "empty file"});
}

TEST(Detect, ExtensionPicksTheWriter) {
  EXPECT_EQ(rangeFormatFromExtension("a/b.range"), RangeFormat::Usf);
  EXPECT_EQ(rangeFormatFromExtension("b.USF"), RangeFormat::Usf);
  EXPECT_EQ(rangeFormatFromExtension("b.pcd"), RangeFormat::Pcd);
  EXPECT_EQ(rangeFormatFromExtension("b.Pgm"), RangeFormat::Pgm);
  expectError<InputError>([] { rangeFormatFromExtension("b.txt"); }, {"b.txt", ".txt"});
  expectError<InputError>([] { rangeFormatFromExtension("dir.pcd/file"); }, {"dir.pcd/file"});

  const std::string dir = testDir();
  const RangeImage img = randomImage(3, 2, 4095, false, 32);
  for (const char* ext : {".range", ".usf", ".pcd", ".pgm"}) {
    writeRangeImage(dir + "/x" + ext, img);
    const RangeImage back = readRangeImage(dir + "/x" + ext);
    EXPECT_TRUE(test::sameBits(back.range, img.range)) << ext;
    EXPECT_EQ(back.valid, img.valid) << ext;
  }
  EXPECT_EQ(detectRangeFormat(dir + "/x.usf"), RangeFormat::Usf);
  EXPECT_EQ(detectRangeFormat(dir + "/x.pgm"), RangeFormat::Pgm);
  expectError<InputError>([&] { writeRangeImage(dir + "/x.png", img); }, {".png"});
  EXPECT_FALSE(test::exists(dir + "/x.png"));
}

TEST(Describe, RangeImageSummaryMatchesAnIndependentCount) {
  const std::string dir = testDir();
  const RangeImage img = randomImage(6, 5, 4095, true, 41);
  double lo = 1e9, hi = -1e9;
  std::size_t valid = 0;
  for (std::size_t i = 0; i < img.size(); ++i)
    if (img.valid[i]) {
      ++valid;
      lo = std::min(lo, img.range[i]);
      hi = std::max(hi, img.range[i]);
    }
  writeUsf(dir + "/a.dat", img);
  const auto j = nlohmann::json::parse(describeFile(dir + "/a.dat"));
  EXPECT_EQ(j.at("file"), dir + "/a.dat");
  EXPECT_EQ(j.at("kind"), "range image");
  EXPECT_EQ(j.at("format"), "usf");
  EXPECT_EQ(j.at("rows"), 6);
  EXPECT_EQ(j.at("cols"), 5);
  EXPECT_EQ(j.at("valid_pixels").get<std::size_t>(), valid);
  EXPECT_EQ(j.at("range_min").get<double>(), lo);
  EXPECT_EQ(j.at("range_max").get<double>(), hi);
  EXPECT_TRUE(j.at("has_intensity").get<bool>());

  RangeImage none(2, 2);  // every pixel invalid
  writePgm(dir + "/none.pgm", none);
  const auto k = nlohmann::json::parse(describeFile(dir + "/none.pgm"));
  EXPECT_EQ(k.at("format"), "pgm");
  EXPECT_EQ(k.at("valid_pixels"), 0);
  EXPECT_TRUE(k.at("range_min").is_null());
  EXPECT_TRUE(k.at("range_max").is_null());
  writeBytes(dir + "/junk", "junk");
  expectError<FormatError>([&] { describeFile(dir + "/junk"); }, {dir + "/junk", "unknown format"});
}

TEST(PcdEncodingNames, ParseAndPrint) {
  for (auto e : {PcdEncoding::Ascii, PcdEncoding::Binary, PcdEncoding::BinaryCompressed})
    EXPECT_EQ(pcdEncodingFromString(toString(e)), e);
  EXPECT_EQ(toString(PcdEncoding::BinaryCompressed), "binary_compressed");
  expectError<InputError>([] { pcdEncodingFromString("zip"); }, {"'zip'", "binary_compressed"});
}

}  // namespace
}  // namespace rangenav
