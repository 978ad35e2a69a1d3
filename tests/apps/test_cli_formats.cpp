// Formats and Unix habits as a user meets them: --version, clouds by extension, invalid points,
// `-` for standard input and output, several files for info, one output flag spelling, the
// intensity beside a PGM.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sstream>
#include <string>

#include "tests/support/CliTest.hpp"

using namespace rangenav::testsupport;

namespace {

void expectOneLineError(const CliRun& r, const std::string& must_contain) {
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(lineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(must_contain), std::string::npos) << r.err;
}

nlohmann::json info(const std::string& args) {
  const CliRun r = runCli("info " + args);
  EXPECT_EQ(r.status, 0) << r.err;
  return nlohmann::json::parse(r.out);
}

/// A simulated flat target at 3 m with 5 % dropout (invalid pixels), once per test binary run.
std::string scan(const std::string& d, const std::string& ext = "range") {
  const std::string img = d + "/flat." + ext;
  const CliRun r = runCli("simulate --scene flat-target:3.0 --model segcomp-perceptron --dropout 0.05 --seed 2 -o " + img);
  EXPECT_EQ(r.status, 0) << r.err;
  return img;
}

const std::string kConvert = "convert --model segcomp-perceptron ";

}  // namespace

TEST(CliFormats, VersionNamesTheProjectVersion) {
  const CliRun r = runCli("--version");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.rfind("rangenav 0.3.0", 0), 0u) << r.out;
  EXPECT_EQ(lineCount(r.out), 1) << r.out;
}

TEST(CliFormats, ConvertWritesTheFormatOfItsExtension) {
  const std::string d = freshDir("cli_formats_ext");
  const std::string img = scan(d);
  ASSERT_EQ(runCli(kConvert + img + " -o " + d + "/c.pcd").status, 0);
  const auto pcd = info(d + "/c.pcd");
  EXPECT_EQ(pcd["rows"], 512);
  const int valid = pcd["valid_pixels"];
  ASSERT_LT(valid, 512 * 512);  // the dropout made invalid pixels

  // PLY: by default the invalid points are left out, and the output says so.
  CliRun r = runCli(kConvert + img + " -o " + d + "/c.ply");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find(std::to_string(512 * 512 - valid) + " invalid points dropped"), std::string::npos) << r.out;
  EXPECT_EQ(slurp(d + "/c.ply").rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  auto ply = info(d + "/c.ply");
  EXPECT_EQ(ply["format"], "ply");
  EXPECT_EQ(ply["kind"], "cloud");
  EXPECT_EQ(ply["valid_pixels"], valid);
  EXPECT_EQ(ply["rows"], 1);
  EXPECT_EQ(ply["cols"], valid);
  EXPECT_EQ(ply["bounding_box"], pcd["bounding_box"]);
  // --invalid nan keeps the organized grid; --encoding ascii writes an ASCII PLY.
  ASSERT_EQ(runCli(kConvert + img + " -o " + d + "/n.ply --invalid nan").status, 0);
  ply = info(d + "/n.ply");
  EXPECT_EQ(ply["rows"], 512);
  EXPECT_EQ(ply["valid_pixels"], valid);
  ASSERT_EQ(runCli(kConvert + img + " -o " + d + "/a.ply --encoding ascii").status, 0);
  EXPECT_EQ(info(d + "/a.ply")["encoding"], "ascii");
  // PCD with --invalid drop: an unorganized list of the valid points.
  ASSERT_EQ(runCli(kConvert + img + " -o " + d + "/d.pcd --invalid drop").status, 0);
  EXPECT_EQ(info(d + "/d.pcd")["cols"], valid);
  // XYZ text, read back by info.
  ASSERT_EQ(runCli(kConvert + img + " -o " + d + "/c.xyz").status, 0);
  EXPECT_EQ(info(d + "/c.xyz")["valid_pixels"], valid);
  // render reads every format readers.pcd reads.
  r = runCli("render " + d + "/c.ply -o " + d + "/c.png --size 320x240");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(exists(d + "/c.png"));

  // Unknown or missing extensions are refused, and nothing is written.
  expectOneLineError(runCli(kConvert + img + " -o " + d + "/x.las"), "'.las'");
  expectOneLineError(runCli(kConvert + img + " -o " + d + "/noext"), "--format");
  expectOneLineError(runCli(kConvert + img + " -o " + d + "/x.pcd --format ply"), "contradicts");
  expectOneLineError(runCli(kConvert + img + " -o " + d + "/x.ply --invalid zero"), "--invalid");
  EXPECT_FALSE(exists(d + "/x.las"));
  EXPECT_FALSE(exists(d + "/noext"));
  EXPECT_FALSE(exists(d + "/x.ply"));
}

TEST(CliFormats, DashReadsStandardInputAndWritesStandardOutput) {
  const std::string d = freshDir("cli_formats_dash");
  const std::string img = scan(d);
  ASSERT_EQ(runCli(kConvert + img + " -o " + d + "/file.pcd").status, 0);
  // convert - -o - --format pcd: the same bytes as through files; the message goes to stderr.
  CliRun r = runCli(kConvert + "- -o - --format pcd < " + img);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.out == slurp(d + "/file.pcd")) << r.out.size() << " bytes";
  EXPECT_NE(r.err.find("converted <stdin>"), std::string::npos) << r.err;
  expectOneLineError(runCli(kConvert + "- -o - < " + img), "--format");
  expectOneLineError(runCli(kConvert + "- -o " + d + "/x.pcd < /dev/null"), "<stdin>");

  // info - and info /dev/stdin, sniffing the content.
  auto j = info("- < " + d + "/file.pcd");
  EXPECT_EQ(j["file"], "<stdin>");
  EXPECT_EQ(j["kind"], "cloud");
  j = info("/dev/stdin < " + img);
  EXPECT_EQ(j["kind"], "range image");
  EXPECT_EQ(j["format"], "usf");
}

TEST(CliFormats, InfoOnSeveralFilesPrintsAnArray) {
  const std::string d = freshDir("cli_formats_many");
  const std::string img = scan(d);
  ASSERT_EQ(runCli(kConvert + img + " -o " + d + "/c.ply").status, 0);
  const auto one = info(img);
  EXPECT_TRUE(one.is_object());
  const auto many = info(img + " " + d + "/c.ply");
  ASSERT_TRUE(many.is_array());
  ASSERT_EQ(many.size(), 2u);
  EXPECT_EQ(many[0], one);
  EXPECT_EQ(many[1]["file"], d + "/c.ply");
  EXPECT_EQ(many[1]["format"], "ply");
  expectOneLineError(runCli("info " + img + " " + d + "/missing.pcd"), "missing.pcd");
}

TEST(CliFormats, OneOutputFlagSpellingWithTheOldOnesKept) {
  const std::string d = freshDir("cli_formats_flags");
  for (const char* flag : {"-o", "--out", "--output"}) {
    const std::string img = d + "/s" + std::string(flag).substr(flag[1] == '-' ? 2 : 1) + ".range";
    ASSERT_EQ(runCli("simulate --scene flat-target:2.0 --model segcomp-perceptron " + std::string(flag) + " " + img).status, 0) << flag;
    const CliRun r = runCli(kConvert + img + " " + flag + " " + img + ".pcd");
    EXPECT_EQ(r.status, 0) << flag << r.err;
    EXPECT_TRUE(exists(img + ".pcd")) << flag;
  }
  // Verbs that write a folder take the same spellings.
  for (const char* verb : {"demo", "run", "batch", "navigate", "navigate-suite", "merge-manifests", "render"}) {
    const CliRun r = runCli(std::string(verb) + " --help");
    EXPECT_NE(r.out.find("-o,--out,--output"), std::string::npos) << verb << "\n" << r.out;
  }
}

TEST(CliFormats, ConvertAndInfoReadTheIntensityBesideAPgm) {
  const std::string d = freshDir("cli_formats_pgm");
  const std::string img = scan(d, "pgm");
  ASSERT_TRUE(exists(d + "/flat.intensity.pgm"));
  const auto j = info(img);
  EXPECT_EQ(j["has_intensity"], true);
  EXPECT_EQ(j["intensity_file"], d + "/flat.intensity.pgm");
  ASSERT_EQ(runCli(kConvert + img + " -o " + d + "/c.xyz").status, 0);
  std::istringstream text(slurp(d + "/c.xyz"));
  std::string header, line;
  std::getline(text, header);
  EXPECT_EQ(header, "// x y z intensity");
  int finite = 0, lines = 0;
  while (std::getline(text, line)) {
    std::istringstream in(line);
    double x, y, z, i;
    ASSERT_TRUE(in >> x >> y >> z >> i) << line;
    ++lines;
    finite += i > 0;
  }
  EXPECT_EQ(lines, j["valid_pixels"].get<int>());
  EXPECT_GT(finite, lines / 2);  // the flat target reflects: intensities, not NaN
}
