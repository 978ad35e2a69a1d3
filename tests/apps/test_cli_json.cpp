// --json on every verb that prints results, as a script uses it: stdout is one JSON document and
// nothing else, and it carries the numbers of the text output (tests/support/JsonText.hpp);
// `info --stats` against statistics computed here from the values written into small files;
// progress lines on stderr (plain when stderr is not a terminal, none with --quiet).
// The calibration verbs are checked in test_calibrate_cli.cpp, on the data set made there.
#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "io/RangeIO.hpp"
#include "tests/support/CliTest.hpp"
#include "tests/support/JsonText.hpp"

using namespace rangenav::testsupport;
using nlohmann::json;

namespace {

/// Runs `args` as text and with --json (-q: nothing on stderr); the JSON must parse, and the
/// text's numbers must be in it. Returns the parsed JSON.
json textAndJson(const std::string& args, const std::string& what, CliRun* text_run = nullptr) {
  const CliRun text = runCli(args);
  EXPECT_EQ(text.status, 0) << what << ": " << text.err;
  const CliRun js = runCli("--json -q " + args);
  EXPECT_EQ(js.status, 0) << what << ": " << js.err;
  EXPECT_EQ(js.err, "") << what << ": --json -q prints nothing on stderr";
  json j;
  try {
    j = json::parse(js.out);  // one document: parse() refuses anything after it
  } catch (const json::exception& e) {
    ADD_FAILURE() << what << ": --json output is not one JSON document: " << e.what() << "\n" << js.out;
    return j;
  }
  expectTextNumbersInJson(text.out, j, what);
  if (text_run) *text_run = text;
  return j;
}

/// Field statistics computed here: values with `valid` false (or non-finite) are invalid.
struct Expected {
  std::size_t count = 0, invalid = 0;
  double min = std::numeric_limits<double>::infinity(), max = -std::numeric_limits<double>::infinity(), sum = 0;
  void add(double v, bool valid = true) {
    if (!valid || !std::isfinite(v)) {
      ++invalid;
      return;
    }
    ++count;
    sum += v;
    if (v < min) min = v;
    if (v > max) max = v;
  }
};

void expectStats(const json& s, const Expected& e, const std::string& what) {
  ASSERT_TRUE(s.is_object()) << what;
  EXPECT_EQ(s["count"].get<std::size_t>(), e.count) << what;
  EXPECT_EQ(s["invalid"].get<std::size_t>(), e.invalid) << what;
  if (e.count == 0) {
    EXPECT_TRUE(s["min"].is_null() && s["max"].is_null() && s["mean"].is_null()) << what << s;
    return;
  }
  EXPECT_DOUBLE_EQ(s["min"].get<double>(), e.min) << what;
  EXPECT_DOUBLE_EQ(s["max"].get<double>(), e.max) << what;
  EXPECT_NEAR(s["mean"].get<double>(), e.sum / static_cast<double>(e.count), 1e-12 * (1 + std::fabs(e.max))) << what;
}

/// `info --stats FILE`, text and --json (the same: info always prints JSON).
json infoStats(const std::string& file) {
  const CliRun r = runCli("info --stats " + file);
  EXPECT_EQ(r.status, 0) << r.err;
  const CliRun js = runCli("--json info --stats " + file);
  EXPECT_EQ(js.out, r.out) << "info prints the same with and without --json";
  return json::parse(r.out);
}

std::string pgm8(int rows, int cols, const std::vector<int>& v) {
  std::string s = "P5\n" + std::to_string(cols) + " " + std::to_string(rows) + "\n255\n";
  for (int x : v) s += static_cast<char>(static_cast<unsigned char>(x));
  return s;
}

}  // namespace

TEST(CliJson, TheNumberCheckFindsWhatTheTextAndTheJsonDoNotShare) {
  const json j = {{"rms_m", 0.00204}, {"n", 13}, {"file", "plane_07.pcd"}, {"rounds", {1, 2, 3}}, {"t_s", 0.5}};
  // Printed rounded, in mm, as an array size, inside a name (ignored), as a duration (ignored).
  expectTextNumbersInJson("RMS 2.04 mm, 13 inliers, 3 rounds, plane_07.pcd in 977 ms, H0 13\n", j, "same");
  EXPECT_NONFATAL_FAILURE(expectTextNumbersInJson("RMS 2.05 mm\n", j, "other"), "2.05");
  EXPECT_NONFATAL_FAILURE(expectTextNumbersInJson("14 inliers\n", j, "other"), "14");
  EXPECT_NONFATAL_FAILURE(expectTextNumbersInJson("offset -0.5 m\n", j, "other"), "-0.5");
  EXPECT_NONFATAL_FAILURE(expectTextNumbersInJson("no figures\n", j, "none"), "no numbers");
  const std::vector<PrintedNumber> p = printedNumbers("1.60-9.33 m, 1.866e-07 m, 512x512, chi2/dof 0.999");
  ASSERT_EQ(p.size(), 4u);
  EXPECT_EQ(p[0].token, "1.60");
  EXPECT_EQ(p[1].token, "9.33");
  EXPECT_DOUBLE_EQ(p[2].value, 1.866e-07);
  EXPECT_DOUBLE_EQ(p[2].half_ulp, 0.5e-10 * (1 + 1e-9));
  EXPECT_EQ(p[3].token, "0.999");
}

TEST(CliJson, SimulateConvertRenderDemo) {
  const std::string d = freshDir("cli_json_sim");
  const std::string model = d + "/small.yaml";
  writeText(model, "profile: segcomp-perceptron\nrows: 60\ncols: 80\n");
  // simulate (with dropped pixels, so the counts differ)
  json j = textAndJson("simulate --scene calibration-room --model " + model + " -o " + d + "/a.pgm --truth " + d +
                           "/a.truth.pcd --dropout 0.1 --seed 4",
                       "simulate");
  EXPECT_EQ(j["rows"], 60);
  EXPECT_EQ(j["cols"], 80);
  EXPECT_GT(j["dropout_pixels"].get<int>(), 0);
  EXPECT_EQ(j["valid_pixels"].get<int>() + j["no_hit_pixels"].get<int>() + j["standoff_pixels"].get<int>() +
                j["wrapped_pixels"].get<int>() + j["dropout_pixels"].get<int>(),
            60 * 80);
  EXPECT_EQ(j["outputs"], json({d + "/a.pgm", d + "/a.intensity.pgm", d + "/a.truth.pcd"}));
  const json info = json::parse(runCli("info " + d + "/a.pgm").out);
  EXPECT_EQ(info["valid_pixels"], j["valid_pixels"]);
  // convert: organized PCD, and PLY with the invalid points dropped
  j = textAndJson("convert --model " + model + " " + d + "/a.pgm -o " + d + "/a.pcd", "convert pcd");
  EXPECT_EQ(j["valid_points"], info["valid_pixels"]);
  EXPECT_EQ(j["points"], 60 * 80);
  EXPECT_EQ(j["organized"], true);
  EXPECT_EQ(j["invalid_dropped"], 0);
  j = textAndJson("convert --model " + model + " " + d + "/a.pgm -o " + d + "/a.ply", "convert ply");
  EXPECT_EQ(j["format"], "ply");
  EXPECT_EQ(j["invalid_dropped"].get<int>(), 60 * 80 - info["valid_pixels"].get<int>());
  // convert -o -: the cloud is on stdout, so the summary (text or JSON) goes to stderr
  const CliRun piped = runCli("--json convert --model " + model + " " + d + "/a.pgm -o - --format xyz");
  ASSERT_EQ(piped.status, 0) << piped.err;
  EXPECT_EQ(json::parse(piped.err)["output"], "-");
  EXPECT_EQ(piped.out.rfind("// x y z", 0), 0u) << piped.out.substr(0, 40);
  // render
  j = textAndJson("render " + d + "/a.pcd -o " + d + "/a.png --size 320x240", "render");
  EXPECT_EQ(j["points"], info["valid_pixels"]);
  EXPECT_EQ(j["width"], 320);
  EXPECT_EQ(j["height"], 240);
  // demo (its JSON is summary.json plus the outputs)
  j = textAndJson("demo --model " + model + " -o " + d + "/demo", "demo");
  EXPECT_GE(j["planes"].size(), 1u);
  std::system(("rm -rf '" + d + "'").c_str());
}

TEST(CliJson, RunBatchMergeManifestsStages) {
  const std::string d = freshDir("cli_json_run");
  const std::string pipe = sourcePath("configs/pipelines/range-planes.yaml");
  ASSERT_EQ(runCli("simulate --scene calibration-room -o " + d + "/a.range --seed 1").status, 0);
  ASSERT_EQ(runCli("simulate --scene validation-boxes -o " + d + "/b.range --seed 2").status, 0);
  // run: text lines as each input finishes; one document with every run
  json j = textAndJson("run " + pipe + " " + d + "/a.range " + d + "/b.range -o " + d + "/run", "run");
  ASSERT_EQ(j["runs"].size(), 2u);
  EXPECT_EQ(j["runs"][1]["input"], d + "/b.range");
  EXPECT_EQ(j["runs"][0]["stages"], 7);
  EXPECT_EQ(j["runs"][0]["outputs"], json({d + "/run/a.pcd", d + "/run/a.summary.json"}));
  j = textAndJson("run --validate " + pipe + " " + d + "/a.range", "run --validate");
  EXPECT_EQ(j["validated"][0]["valid"], true);
  // batch: the progress lines are plain (stderr is a file here) and absent with --quiet
  CliRun text;
  j = textAndJson("batch " + pipe + " --inputs '" + d + "/*.range' -j 2 -o " + d + "/batch", "batch", &text);
  EXPECT_NE(text.err.find("rangenav: [2/2] ok "), std::string::npos) << text.err;
  EXPECT_EQ(text.err.find('\r'), std::string::npos) << text.err;
  EXPECT_EQ(j["inputs"], 2);
  EXPECT_EQ(j["ok"], 2);
  EXPECT_EQ(j["failed"], 0);
  EXPECT_EQ(j["jobs"], 2);
  EXPECT_EQ(j["manifest"], d + "/batch/batch-manifest.json");
  const json manifest = json::parse(slurp(d + "/batch/batch-manifest.json"));
  EXPECT_EQ(manifest["kind"], "rangenav.batch-manifest");
  j = textAndJson("batch --validate " + pipe + " --inputs '" + d + "/*.range' -o " + d + "/batch", "batch --validate");
  EXPECT_EQ(j["inputs"], 2);
  // merge-manifests of two shards
  for (const char* shard : {"0/2", "1/2"})
    ASSERT_EQ(runCli("-q batch " + pipe + " --inputs '" + d + "/*.range' --shard " + shard + " -o " + d + "/shards").status, 0);
  j = textAndJson("merge-manifests " + d + "/shards/batch-manifest.shard-0-of-2.json " + d +
                      "/shards/batch-manifest.shard-1-of-2.json -o " + d + "/all.json",
                  "merge-manifests");
  EXPECT_EQ(j["manifests"], 2);
  EXPECT_EQ(j["inputs"], 2);
  EXPECT_EQ(j["ok"], 2);
  EXPECT_TRUE(j["missing_shards"].empty());
  // stages: the global --json prints what `stages --json` prints
  const CliRun own = runCli("stages --json"), global = runCli("--json stages");
  EXPECT_EQ(global.out, own.out);
  EXPECT_NO_THROW(json::parse(global.out));
  std::system(("rm -rf '" + d + "'").c_str());
}

TEST(CliJson, NavigateAndNavigateSuite) {
  const std::string d = freshDir("cli_json_nav");
  json j = textAndJson("navigate --world " + sourcePath("configs/worlds/corner.yaml") + " --planner optimistic -o " + d +
                           "/nav",
                       "navigate");
  EXPECT_EQ(j, json::parse(slurp(d + "/nav/result.json")));
  // navigate-suite prints suite.md, whose compute-time column has no unit: compared with the JSON
  // of the same run (which wrote that suite.md), not with another run's timings.
  const std::string suite = "navigate-suite --worlds-dir '' --random 1 --seed 3 --planners optimistic -o " + d + "/suite";
  const CliRun text = runCli("-q " + suite);
  ASSERT_EQ(text.status, 0) << text.err;
  EXPECT_EQ(text.out, slurp(d + "/suite/suite.md"));
  const CliRun js = runCli("--json -q " + suite);
  ASSERT_EQ(js.status, 0) << js.err;
  EXPECT_EQ(js.err, "");
  j = json::parse(js.out);
  EXPECT_EQ(j, json::parse(slurp(d + "/suite/suite.json")));
  expectTextNumbersInJson(slurp(d + "/suite/suite.md"), j, "navigate-suite");
  std::system(("rm -rf '" + d + "'").c_str());
}

TEST(CliJson, ProgressOnATerminalIsOneLineRewrittenInPlace) {
  // script(1) (util-linux, Essential in Debian) runs the command on a pseudo-terminal.
  const std::string d = freshDir("cli_json_tty");
  const std::string cmd = std::string(RANGENAV_CLI) + " navigate-suite --worlds-dir '' --random 2 --seed 5 --planners optimistic -o " + d + "/s";
  const std::string log = d + "/tty.log";
  ASSERT_EQ(std::system(("script -qec \"" + cmd + "\" /dev/null > " + log + " 2>&1").c_str()), 0) << slurp(log);
  const std::string tty = slurp(log);
  EXPECT_NE(tty.find("\rrangenav navigate-suite: 1/2 (50 %)"), std::string::npos) << tty;
  EXPECT_NE(tty.find("\rrangenav navigate-suite: 2/2 (100 %)"), std::string::npos) << tty;
  // --quiet: no progress on the terminal either.
  ASSERT_EQ(std::system(("script -qec \"" + cmd + " -q\" /dev/null > " + log + " 2>&1").c_str()), 0) << slurp(log);
  EXPECT_EQ(slurp(log).find("rangenav navigate-suite:"), std::string::npos) << slurp(log);
  std::system(("rm -rf '" + d + "'").c_str());
}

TEST(CliJson, InfoStatsMatchAnIndependentComputation) {
  const std::string d = freshDir("cli_json_stats");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // PCD (ascii, organized 2 x 3) with invalid points and one NaN intensity of a valid point.
  const std::vector<std::vector<double>> pcd = {{1, 2, 3, 10},         {nan, nan, nan, nan}, {-1.5, 0.25, 4, 12},
                                                {0.5, -2, 3.5, nan},   {2.25, 1, 5, 7},      {nan, nan, nan, 3}};
  std::string text = "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
                     "WIDTH 3\nHEIGHT 2\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 6\nDATA ascii\n";
  Expected e[4];
  for (const auto& p : pcd) {
    for (int k = 0; k < 4; ++k) {
      text += (k ? " " : "") + (std::isnan(p[k]) ? std::string("nan") : std::to_string(p[k]));
      e[k].add(p[k]);
    }
    text += "\n";
  }
  writeText(d + "/c.pcd", text);
  json j = infoStats(d + "/c.pcd");
  const char* names[] = {"x", "y", "z", "intensity"};
  for (int k = 0; k < 4; ++k) expectStats(j["stats"][names[k]], e[k], std::string("pcd ") + names[k]);
  EXPECT_EQ(j["valid_pixels"], 4);
  // PLY (ascii), no intensity: no intensity statistics.
  const std::vector<std::vector<double>> ply = {{0.125, -3, 1}, {4, 0.5, -2.75}, {-1, 1, 1}};
  text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  Expected f[3];
  for (const auto& p : ply) {
    text += std::to_string(p[0]) + " " + std::to_string(p[1]) + " " + std::to_string(p[2]) + "\n";
    for (int k = 0; k < 3; ++k) f[k].add(p[k]);
  }
  writeText(d + "/c.ply", text);
  j = infoStats(d + "/c.ply");
  for (int k = 0; k < 3; ++k) expectStats(j["stats"][names[k]], f[k], std::string("ply ") + names[k]);
  EXPECT_FALSE(j["stats"].contains("intensity"));
  // XYZ with intensity.
  const std::vector<std::vector<double>> xyz = {{1, 2, 3, 0.5}, {-4, 5.5, 6, 1.5}, {7, -8, 9.25, 100}, {0, 0, 1, 2}};
  text = "// x y z intensity\n";
  Expected g[4];
  for (const auto& p : xyz) {
    for (int k = 0; k < 4; ++k) {
      text += (k ? " " : "") + std::to_string(p[k]);
      g[k].add(p[k]);
    }
    text += "\n";
  }
  writeText(d + "/c.xyz", text);
  j = infoStats(d + "/c.xyz");
  for (int k = 0; k < 4; ++k) expectStats(j["stats"][names[k]], g[k], std::string("xyz ") + names[k]);
  // PGM (8-bit; 0 = no return) and the intensity beside it.
  const std::vector<int> range = {0, 10, 20, 255, 0, 7, 9, 0, 100, 3, 3, 1};
  const std::vector<int> inten = {5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 250};
  writeText(d + "/r.pgm", pgm8(3, 4, range));
  writeText(d + "/r.intensity.pgm", pgm8(3, 4, inten));
  Expected pr, pi;
  for (std::size_t i = 0; i < range.size(); ++i) {
    pr.add(range[i], range[i] != 0);
    pi.add(inten[i]);
  }
  j = infoStats(d + "/r.pgm");
  expectStats(j["stats"]["range"], pr, "pgm range");
  expectStats(j["stats"]["intensity"], pi, "pgm intensity");
  // --invalid-value none: every pixel has a return.
  const json all = json::parse(runCli("info --stats --invalid-value none " + d + "/r.pgm").out);
  Expected pn;
  for (int v : range) pn.add(v);
  expectStats(all["stats"]["range"], pn, "pgm range, --invalid-value none");
  // USF made by the simulator with dropped pixels; the values from the image the reader returns.
  writeText(d + "/small.yaml", "profile: segcomp-perceptron\nrows: 30\ncols: 40\n");
  ASSERT_EQ(runCli("simulate --scene calibration-room --model " + d + "/small.yaml -o " + d + "/u.range --dropout 0.2 --seed 9")
                .status,
            0);
  const rangenav::RangeImage img = rangenav::readRangeImage(d + "/u.range");
  Expected ur, ui;
  for (std::size_t i = 0; i < img.size(); ++i) {
    ur.add(img.range[i], img.valid[i] != 0);
    if (img.hasIntensity()) ui.add(img.intensity[i]);
  }
  ASSERT_GT(ur.invalid, 0u);
  j = infoStats(d + "/u.range");
  expectStats(j["stats"]["range"], ur, "usf range");
  if (img.hasIntensity()) expectStats(j["stats"]["intensity"], ui, "usf intensity");
  EXPECT_EQ(j["stats"].contains("intensity"), img.hasIntensity());
  // Several files: one object each, stats in every one; without --stats no stats key.
  const json many = json::parse(runCli("info --stats " + d + "/c.pcd " + d + "/r.pgm").out);
  ASSERT_EQ(many.size(), 2u);
  EXPECT_TRUE(many[0].contains("stats") && many[1].contains("stats"));
  EXPECT_FALSE(json::parse(runCli("info " + d + "/c.pcd").out).contains("stats"));
  std::system(("rm -rf '" + d + "'").c_str());
}
