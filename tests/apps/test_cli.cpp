// The rangenav command line as a user runs it: exit codes, one-line errors, no leftovers.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <dirent.h>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/support/CliTest.hpp"

using namespace rangenav::testsupport;

namespace {

int countEntries(const std::string& dir) {
  int n = 0;
  if (DIR* d = ::opendir(dir.c_str())) {
    while (dirent* e = ::readdir(d))
      if (std::string(e->d_name) != "." && std::string(e->d_name) != "..") ++n;
    ::closedir(d);
  }
  return n;
}

void expectOneLineError(const CliRun& r, const std::string& must_contain) {
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(lineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(must_contain), std::string::npos) << r.err;
}

}  // namespace

TEST(Cli, HelpForEveryVerb) {
  for (const char* verb : {"", "simulate", "convert", "info", "demo"}) {
    const CliRun r = runCli(std::string(verb) + " --help");
    EXPECT_EQ(r.status, 0) << verb;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << verb << r.out;
  }
}

TEST(Cli, NoVerbOrUnknownOptionIsBadUsage) {
  EXPECT_EQ(runCli("").status, 2);
  EXPECT_EQ(runCli("frobnicate").status, 2);
  const CliRun r = runCli("info --bogus x");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(lineCount(r.err), 1) << r.err;
}

TEST(Cli, SimulateConvertInfoRoundTrip) {
  const std::string d = freshDir("cli_sim");
  for (const char* ext : {"range", "pcd", "pgm"}) {
    const std::string img = d + "/flat." + ext;
    CliRun r = runCli("simulate --scene flat-target:3.0 --model segcomp-perceptron -o " + img + " --truth " + d + "/flat_" +
                ext + ".truth.pcd --noise-m 0.002 --seed 3");
    ASSERT_EQ(r.status, 0) << r.err;
    ASSERT_TRUE(exists(img));
    r = runCli("info " + img);
    ASSERT_EQ(r.status, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["kind"], "range image");
    EXPECT_EQ(j["format"], ext == std::string("range") ? "usf" : ext);
    EXPECT_EQ(j["rows"], 512);
    EXPECT_EQ(j["cols"], 512);
    EXPECT_GT(j["valid_pixels"].get<int>(), 200000);
    // flat target at 3 m: raw range near 3.0/delta - r0 = 652 at the centre, larger off-centre
    EXPECT_GT(j["range_min"].get<double>(), 600);
    EXPECT_LT(j["range_max"].get<double>(), 1100);
    const std::string cloud = d + "/flat_" + ext + ".pcd";
    r = runCli("convert --model segcomp-perceptron " + img + " -o " + cloud + " --encoding binary");
    ASSERT_EQ(r.status, 0) << r.err;
    r = runCli("info " + cloud);
    ASSERT_EQ(r.status, 0) << r.err;
    const auto c = nlohmann::json::parse(r.out);
    EXPECT_EQ(c["kind"], "cloud");
    EXPECT_NEAR(c["bounding_box"]["min"][2].get<double>(), 3.0, 0.02);
    EXPECT_NEAR(c["bounding_box"]["max"][2].get<double>(), 3.0, 0.02);
  }
  EXPECT_TRUE(exists(d + "/flat.intensity.pgm"));
}

TEST(Cli, BadInputIsOneLineExitTwoAndLeavesNothing) {
  const std::string d = freshDir("cli_bad");
  // unknown model key
  { std::ofstream(d + "/m.yaml") << "profile: segcomp-perceptron\nh_fov: 3\n"; }
  expectOneLineError(runCli("simulate --scene flat-target --model " + d + "/m.yaml -o " + d + "/x.range"), "h_fov");
  // out-of-range value
  { std::ofstream(d + "/m2.yaml") << "profile: segcomp-perceptron\nrange_unit_m: -1\n"; }
  expectOneLineError(runCli("simulate --scene flat-target --model " + d + "/m2.yaml -o " + d + "/x.range"), "range_unit_m");
  // unknown output extension
  expectOneLineError(runCli("simulate --scene flat-target -o " + d + "/x.jpg"), "x.jpg");
  // bad scene file
  { std::ofstream(d + "/s.yaml") << "name: s\nobjects:\n  - {type: teapot, id: 1}\n"; }
  expectOneLineError(runCli("simulate --scene " + d + "/s.yaml -o " + d + "/x.range"), "s.yaml");
  // missing input, a directory, an empty file, garbage
  expectOneLineError(runCli("convert --model segcomp-perceptron " + d + "/none.range -o " + d + "/x.pcd"), "none.range");
  expectOneLineError(runCli("convert --model segcomp-perceptron " + d + " -o " + d + "/x.pcd"), d);
  { std::ofstream(d + "/empty.range"); }
  expectOneLineError(runCli("convert --model segcomp-perceptron " + d + "/empty.range -o " + d + "/x.pcd"), "empty.range");
  { std::ofstream(d + "/junk.pcd") << "this is not a point cloud\n"; }
  expectOneLineError(runCli("info " + d + "/junk.pcd"), "junk.pcd");
  // image of the wrong size for the model
  { std::ofstream(d + "/small.yaml") << "profile: segcomp-perceptron\nrows: 100\ncols: 120\n"; }
  ASSERT_EQ(runCli("simulate --scene flat-target --model " + d + "/small.yaml -o " + d + "/small.range").status, 0);
  expectOneLineError(runCli("convert --model segcomp-perceptron " + d + "/small.range -o " + d + "/x.pcd"), "small.range");
  // bad encoding, bad --as, unknown profile
  expectOneLineError(runCli("convert --model segcomp-perceptron " + d + "/small.range -o " + d + "/x.pcd --encoding zip"), "zip");
  expectOneLineError(runCli("convert --model segcomp-perceptron --as pinhole " + d + "/small.range -o " + d + "/x.pcd"), "pinhole");
  expectOneLineError(runCli("convert --model nosuchprofile " + d + "/small.range -o " + d + "/x.pcd"), "nosuchprofile");
  // output into a directory that does not exist
  expectOneLineError(runCli("simulate --scene flat-target -o " + d + "/no/such/dir/x.range"), "x.range");
  // Nothing was written but the inputs made above: no x.*, no temporaries.
  EXPECT_FALSE(exists(d + "/x.range"));
  EXPECT_FALSE(exists(d + "/x.pcd"));
  EXPECT_EQ(countEntries(d), 7) << "leftover files in " << d;
}

TEST(Cli, DemoWritesItsOutputsAndFindsTheRoom) {
  const std::string d = freshDir("cli_demo");
  const CliRun r = runCli("demo --out " + d + "/out");
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* f : {"room.range", "room.pcd", "room.truth.pcd", "summary.json"}) EXPECT_TRUE(exists(d + "/out/" + f)) << f;
  const auto j = nlohmann::json::parse(slurp(d + "/out/summary.json"));
  ASSERT_GE(j["planes"].size(), 8u);  // floor, three walls, at least two faces of each box
  for (const auto& p : j["planes"]) {
    EXPECT_LT(p["rms_m"]["mirror"].get<double>(), 0.003) << p;
    EXPECT_GT(p["label_agreement"].get<double>(), 0.95) << p;
    EXPECT_LT(p["normal_error_deg"].get<double>(), 0.1) << p;
  }
  for (const auto& a : j["angles"]) EXPECT_LT(std::fabs(a["measured_deg"]["mirror"].get<double>() - a["known_deg"].get<double>()), 0.1) << a;
  EXPECT_NE(r.out.find("planes found"), std::string::npos);
}
