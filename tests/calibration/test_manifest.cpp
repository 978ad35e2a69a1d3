// Calibration manifests, targets CSV and validation manifests: what is accepted, and that every
// rejection names file:line:column and says what was expected.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "calibration/Manifest.hpp"
#include "camera/ModelConfig.hpp"
#include "core/Error.hpp"

using namespace rangenav;

namespace {

/// Runs f, expects an exception of type E whose message contains every one of `parts`.
template <typename E, typename F>
void expectError(F f, std::initializer_list<const char*> parts) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const E& e) {
    for (const char* p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what() << " / " << p;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
  }
}

}  // namespace

TEST(CalibrationManifest, ParsesModelImagesTargetsAndOptions) {
  const std::string text =
      "model: perceptron5000-paper\n"
      "images:\n"
      "  - {file: planes/a.pcd, z_m: 1.5}\n"
      "  - {file: /abs/b.pcd, z_m: 2.25}\n"
      "  - {file: c.pcd}\n"
      "targets: t.csv\n"
      "window_px: 5\n"
      "range_sigma_m: 0.003\n";
  const CalibrationManifest m = parseCalibrationManifest(text, "data/set/range.yaml");
  EXPECT_EQ(m.model, "perceptron5000-paper");  // a profile stays a profile
  ASSERT_EQ(m.images.size(), 3u);
  EXPECT_EQ(m.images[0].file, "data/set/planes/a.pcd");
  EXPECT_EQ(m.images[1].file, "/abs/b.pcd");
  EXPECT_DOUBLE_EQ(m.images[0].z_m, 1.5);
  EXPECT_DOUBLE_EQ(m.images[1].z_m, 2.25);
  EXPECT_TRUE(std::isnan(m.images[2].z_m));
  EXPECT_EQ(m.images[1].place, "data/set/range.yaml:4:5");
  EXPECT_EQ(m.targets, "data/set/t.csv");
  EXPECT_EQ(m.window_px, 5);
  EXPECT_DOUBLE_EQ(m.range_sigma_m, 0.003);
  EXPECT_DOUBLE_EQ(m.survey_sigma_m, 0.001);  // default kept

  const CalibrationManifest h =
      parseCalibrationManifest("model: x\nhold: [h2, theta, h2]\nrange_report: r.json\n", "d/m.yaml");
  ASSERT_EQ(h.hold.size(), 2u);
  EXPECT_EQ(h.hold[0], RefineParam::H2);
  EXPECT_EQ(h.hold[1], RefineParam::NodAngle);
  EXPECT_EQ(h.range_report, "d/r.json");
  expectError<ConfigError>([] { parseCalibrationManifest("model: x\nhold: [h2, gamma]\n", "m.yaml"); },
                           {"m.yaml:2:12", "unknown parameter 'gamma'"});

  const CalibrationManifest f = parseCalibrationManifest("model: start.yaml\n", "d/m.yaml");
  EXPECT_EQ(f.model, "d/start.yaml");  // a file is relative to the manifest
}

TEST(CalibrationManifest, ErrorsNameFileLineAndColumn) {
  expectError<ConfigError>([] { parseCalibrationManifest("model: x\nimagez: []\n", "m.yaml"); },
                           {"m.yaml:2:1", "unknown key 'imagez'", "images"});
  expectError<ConfigError>(
      [] { parseCalibrationManifest("model: x\nimages:\n  - {file: a.pcd, z_m: far}\n", "m.yaml"); },
      {"m.yaml:3:24", "z_m", "expected a finite number", "far"});
  expectError<ConfigError>(
      [] { parseCalibrationManifest("model: x\nimages:\n  - {file: a.pcd, z_m: -1}\n", "m.yaml"); },
      {"m.yaml:3:24", "distance > 0"});
  expectError<ConfigError>(
      [] { parseCalibrationManifest("model: x\nimages:\n  - {file: a.pcd, dist: 1}\n", "m.yaml"); },
      {"m.yaml:3:19", "unknown key 'dist'"});
  expectError<ConfigError>([] { parseCalibrationManifest("model: x\nimages: a.pcd\n", "m.yaml"); },
                           {"m.yaml:2:9", "expected a list"});
  expectError<ConfigError>([] { parseCalibrationManifest("images: []\n", "m.yaml"); }, {"m.yaml:1:1", "missing key 'model'"});
  expectError<ConfigError>([] { parseCalibrationManifest("model: x\nwindow_px: 4\n", "m.yaml"); }, {"m.yaml:2:12", "odd"});
  expectError<ConfigError>([] { parseCalibrationManifest("model: [x\n", "m.yaml"); }, {"m.yaml:", "YAML syntax error"});
  expectError<ConfigError>([] { parseCalibrationManifest("", "m.yaml"); }, {"m.yaml:1:1", "empty"});
  // A key that is a list or a map (`? [a, b]`): named as such, not read as the empty key name.
  expectError<ConfigError>([] { parseCalibrationManifest("model: x\n? [a, b]\n: 1\n", "m.yaml"); },
                           {"m.yaml:2", "expected a key name, found a list"});
  expectError<ConfigError>([] { parseCalibrationManifest("model: x\nimages:\n  - {file: a.pcd, {z: 1}: 2}\n", "m.yaml"); },
                           {"m.yaml:3", "expected a key name, found a map"});
}

TEST(TargetsCsv, ParsesAnyColumnOrderCommentsAndRanges) {
  const std::string text =
      "# surveyed 2026-12-01\n"
      "id, row, col, x_m, y_m, z_m, range_units\n"
      "t1, 10.5, 20.25, 0.1, -0.2, 4.5, 1500\n"
      "\n"
      "t2,100,200,1,2,5,1600.5\r\n";
  const TargetsCsv t = parseTargetsCsv(text, "t.csv");
  ASSERT_EQ(t.targets.size(), 2u);
  EXPECT_TRUE(t.has_ranges);
  EXPECT_EQ(t.targets[0].id, "t1");
  EXPECT_DOUBLE_EQ(t.targets[0].row, 10.5);
  EXPECT_DOUBLE_EQ(t.targets[0].col, 20.25);
  EXPECT_DOUBLE_EQ(t.targets[0].position_m.y(), -0.2);
  EXPECT_DOUBLE_EQ(t.targets[1].range_units, 1600.5);
  EXPECT_EQ(t.lines[0], 3);
  EXPECT_EQ(t.lines[1], 5);

  const TargetsCsv n = parseTargetsCsv("id,x_m,y_m,z_m,row,col\na,0,0,1,2,3\n", "n.csv");
  EXPECT_FALSE(n.has_ranges);
  EXPECT_TRUE(std::isnan(n.targets[0].range_units));

  // Writing and reading back gives the same targets.
  const TargetsCsv back = parseTargetsCsv(targetsCsvText(t.targets, true), "back.csv");
  ASSERT_EQ(back.targets.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back.targets[i].id, t.targets[i].id);
    EXPECT_NEAR((back.targets[i].position_m - t.targets[i].position_m).norm(), 0.0, 1e-12);
    EXPECT_DOUBLE_EQ(back.targets[i].col, t.targets[i].col);
    EXPECT_DOUBLE_EQ(back.targets[i].range_units, t.targets[i].range_units);
  }
}

// Found by fuzz_target_csv (fuzz/corpus/fuzz_target_csv/crash-round-trip-digits.csv): the writer
// kept 12 significant digits, so a CSV it wrote from parsed targets read back other numbers.
TEST(TargetsCsv, WrittenTextReadsBackBitForBit) {
  const std::string text =
      "id,x_m,y_m,z_m,row,col\n"
      "t0,.3,0,2,100.5,200.25\n"
      "t1,0,0.1,2.253333333333333333333333333333333333333333333333333333333333,1480.5,260.25\n";
  TargetsCsv t = parseTargetsCsv(text, "t.csv");
  ASSERT_EQ(t.targets.size(), 2u);
  // Numbers no short decimal holds: 1/3, 0.1 + 0.2, a tiny and the largest double.
  t.targets[0].position_m = Eigen::Vector3d(1.0 / 3.0, 0.1 + 0.2, 1.2345678901234567e-300);
  t.targets[0].row = std::numeric_limits<double>::max();
  t.targets[0].range_units = 1.0 / 7.0;
  t.targets[1].range_units = 4095;
  for (const bool ranges : {false, true}) {
    const TargetsCsv back = parseTargetsCsv(targetsCsvText(t.targets, ranges), "back.csv");
    ASSERT_EQ(back.targets.size(), 2u);
    EXPECT_EQ(back.has_ranges, ranges);
    for (std::size_t i = 0; i < 2; ++i) {
      EXPECT_EQ(back.targets[i].id, t.targets[i].id);
      for (int k = 0; k < 3; ++k) EXPECT_EQ(back.targets[i].position_m[k], t.targets[i].position_m[k]) << i << " " << k;
      EXPECT_EQ(back.targets[i].row, t.targets[i].row);
      EXPECT_EQ(back.targets[i].col, t.targets[i].col);
      if (ranges) {
        EXPECT_EQ(back.targets[i].range_units, t.targets[i].range_units);
      }
    }
  }
  EXPECT_EQ(parseTargetsCsv(targetsCsvText(t.targets, false), "b.csv").targets[1].position_m.z(),
            2.253333333333333333333333333333333333333333333333333333333333);
}

// An id the reader would take apart is refused by the writer, which never writes a CSV that reads
// back with fewer targets or other ids (an id '#a' in the second column is fine to read, but
// first on a line it makes a comment).
TEST(TargetsCsv, WriterRefusesIdsTheReaderWouldReadDifferently) {
  const TargetsCsv t = parseTargetsCsv("x_m,id,y_m,z_m,row,col\n0,#a,0,1,2,3\n", "t.csv");
  ASSERT_EQ(t.targets.size(), 1u);
  EXPECT_EQ(t.targets[0].id, "#a");
  expectError<InputError>([&] { targetsCsvText(t.targets, false); }, {"'#a'", "starts with '#'"});
  for (const char* bad : {"", "a,b", "a\nb", " a", "a\t"}) {
    std::vector<FovTarget> v(1);
    v[0].id = bad;
    v[0].position_m.z() = 1;
    expectError<InputError>([&] { targetsCsvText(v, false); }, {"cannot write target id"});
  }
}

TEST(TargetsCsv, EveryLineIsChecked) {
  const std::string h = "id,x_m,y_m,z_m,row,col\n";
  expectError<FormatError>([&] { parseTargetsCsv(h + "a,0,0,1,2,3\nb,0,0,1,2\n", "t.csv"); },
                           {"t.csv:3:", "expected 6 comma-separated fields", "got 5"});
  expectError<FormatError>([&] { parseTargetsCsv(h + "a,0,x0,1,2,3\n", "t.csv"); },
                           {"t.csv:2:5", "column 'y_m'", "expected a finite number", "x0"});
  expectError<FormatError>([&] { parseTargetsCsv(h + "a,0,0,-2.5,2,3\n", "t.csv"); },
                           {"t.csv:2:7", "behind the scanner", "z_m > 0"});
  expectError<FormatError>([&] { parseTargetsCsv(h + "a,0,0,0,2,3\n", "t.csv"); }, {"t.csv:2:7", "behind the scanner"});
  expectError<FormatError>([&] { parseTargetsCsv(h + "a,0,0,1,2,3\na,0,0,2,5,6\n", "t.csv"); },
                           {"t.csv:3:1", "'a' repeats line 2"});
  expectError<FormatError>([&] { parseTargetsCsv(h + "a,0,0,1,-2,3\n", "t.csv"); }, {"t.csv:2:9", "row"});
  expectError<FormatError>([&] { parseTargetsCsv(h + "a,0,0,1,2,nan\n", "t.csv"); }, {"t.csv:2:11", "column 'col'"});
  expectError<FormatError>([] { parseTargetsCsv("id,x_m,y_m,z_m,row\n", "t.csv"); }, {"t.csv:1:1", "lacks the column 'col'"});
  expectError<FormatError>([] { parseTargetsCsv("id,x_m,y_m,z_m,row,col,colour\n", "t.csv"); },
                           {"t.csv:1:24", "unknown column 'colour'"});
  expectError<FormatError>([] { parseTargetsCsv("id,x_m,x_m,z_m,row,col\n", "t.csv"); }, {"t.csv:1:8", "given twice"});
  expectError<FormatError>([] { parseTargetsCsv("# nothing\n\n", "t.csv"); }, {"t.csv:1:1", "empty targets file"});
}

TEST(TargetsCsv, TargetsOutsideTheImageAreRefused) {
  const TargetsCsv t = parseTargetsCsv("id,x_m,y_m,z_m,row,col\na,0,0,1,2,3\nb,0,0,1,511.5,3\n", "t.csv");
  expectError<InputError>([&] { checkTargetsInImage(t, profile("perceptron5000-paper")); },
                          {"t.csv:3", "'b'", "outside the 512x512 image"});
  const TargetsCsv ok = parseTargetsCsv("id,x_m,y_m,z_m,row,col\na,0,0,1,511,511\n", "t.csv");
  EXPECT_NO_THROW(checkTargetsInImage(ok, profile("perceptron5000-paper")));
}

TEST(ValidationManifest, ParsesSeedsAnglesThresholdsAndReports) {
  const std::string text =
      "start_model: perceptron5000-paper\n"
      "reports: {range: r.json, refine: f.json}\n"
      "thresholds: {plane_rms_m: 0.005}\n"
      "plane_extraction: {min_points: 800}\n"
      "targets: t.csv\n"
      "images:\n"
      "  - file: room.range\n"
      "    planes:\n"
      "      - {id: floor, pixel: [470, 256]}\n"
      "      - {id: wall, pixel: [100, 256]}\n"
      "    angles:\n"
      "      - {a: floor, b: wall, known_deg: 90}\n"
      "  - file: other.range\n"
      "    planes: auto\n";
  const ValidationManifest v = parseValidationManifest(text, "v/V.yaml");
  EXPECT_EQ(v.start_model, "perceptron5000-paper");
  EXPECT_EQ(v.range_report, "v/r.json");
  EXPECT_EQ(v.fov_report, "");
  EXPECT_EQ(v.refine_report, "v/f.json");
  EXPECT_EQ(v.targets, "v/t.csv");
  EXPECT_DOUBLE_EQ(v.thresholds.plane_rms_m, 0.005);
  EXPECT_DOUBLE_EQ(v.thresholds.angle_error_deg, 0.5);
  EXPECT_EQ(v.min_points, 800);
  ASSERT_EQ(v.images.size(), 2u);
  EXPECT_EQ(v.images[0].file, "v/room.range");
  ASSERT_EQ(v.images[0].planes.size(), 2u);
  EXPECT_EQ(v.images[0].planes[0].id, "floor");
  EXPECT_EQ(v.images[0].planes[0].row, 470);
  EXPECT_EQ(v.images[0].planes[0].col, 256);
  ASSERT_EQ(v.images[0].angles.size(), 1u);
  EXPECT_DOUBLE_EQ(v.images[0].angles[0].known_deg, 90.0);
  EXPECT_TRUE(v.images[1].auto_planes);
}

TEST(ValidationManifest, ErrorsNameFileLineAndColumn) {
  const std::string head = "images:\n  - file: a.range\n    planes:\n      - {id: floor, pixel: [470, 256]}\n";
  expectError<ConfigError>([&] { parseValidationManifest(head + "    angles:\n      - {a: floor, b: roof, known_deg: 90}\n", "V.yaml"); },
                           {"V.yaml:6:23", "no plane with id 'roof'"});
  expectError<ConfigError>([&] { parseValidationManifest(head + "    angles:\n      - {a: floor, b: floor, known_deg: 0}\n", "V.yaml"); },
                           {"V.yaml:6", "two different planes"});
  expectError<ConfigError>([&] { parseValidationManifest(head + "    angles:\n      - {a: floor, b: x, known_deg: 120}\n", "V.yaml"); },
                           {"V.yaml:6", "[0, 90]"});
  expectError<ConfigError>(
      [] { parseValidationManifest("images:\n  - file: a.range\n    planes:\n      - {id: f, pixel: [1.5, 2]}\n", "V.yaml"); },
      {"V.yaml:4:24", "[row, col]"});
  // Found by fuzz_validation_manifest (fuzz/corpus/fuzz_validation_manifest/crash-pixel-4e9.yaml):
  // a seed pixel beyond int was converted to int (UBSan: 4e+09 is outside the range of int).
  for (const char* px : {"[4E9, 256]", "[0, 1e300]", "[67108864, 0]"})
    expectError<ConfigError>(
        [&] {
          parseValidationManifest(std::string("images:\n  - file: a.range\n    planes:\n      - {id: f, pixel: ") + px + "}\n",
                                  "V.yaml");
        },
        {"V.yaml:4:24", "[row, col]", "below 2^26"});
  EXPECT_EQ(parseValidationManifest("images:\n  - file: a.range\n    planes:\n      - {id: f, pixel: [67108863, 0]}\n", "V.yaml")
                .images[0].planes[0].row, 67108863);
  expectError<ConfigError>([] { parseValidationManifest("images:\n  - file: a.range\n    planes: some\n", "V.yaml"); },
                           {"V.yaml:3:13", "'auto'"});
  expectError<ConfigError>([] { parseValidationManifest("images: []\n", "V.yaml"); }, {"V.yaml:1:9", "non-empty"});
  expectError<ConfigError>([] { parseValidationManifest("thresholds: {plane_rms: 1}\nimages: []\n", "V.yaml"); },
                           {"V.yaml:1:14", "unknown key 'plane_rms'"});
  expectError<ConfigError>([] { parseValidationManifest("thresholds: {? [a]: 1}\nimages: []\n", "V.yaml"); },
                           {"V.yaml:1", "expected a key name, found a list"});
}

namespace {

void expectSameManifest(const CalibrationManifest& a, const CalibrationManifest& b) {
  EXPECT_EQ(a.path, b.path);
  EXPECT_EQ(a.model, b.model);
  EXPECT_EQ(a.targets, b.targets);
  EXPECT_EQ(a.range_report, b.range_report);
  EXPECT_EQ(a.hold, b.hold);
  EXPECT_EQ(a.window_px, b.window_px);
  EXPECT_EQ(a.pixel_sigma_px, b.pixel_sigma_px);   // exact: the writer gives the shortest exact text
  EXPECT_EQ(a.survey_sigma_m, b.survey_sigma_m);
  EXPECT_EQ(a.range_sigma_m, b.range_sigma_m);
  EXPECT_EQ(a.plane_distance_sigma_m, b.plane_distance_sigma_m);
  EXPECT_EQ(a.samples_per_plane, b.samples_per_plane);
  ASSERT_EQ(a.images.size(), b.images.size());
  for (std::size_t i = 0; i < a.images.size(); ++i) {
    EXPECT_EQ(a.images[i].file, b.images[i].file);
    if (std::isnan(a.images[i].z_m))
      EXPECT_TRUE(std::isnan(b.images[i].z_m));
    else
      EXPECT_EQ(a.images[i].z_m, b.images[i].z_m);
  }
}

}  // namespace

TEST(ManifestWriter, CalibrationManifestRoundTripsThroughTheParser) {
  // Every key, awkward numbers, a path with a space and a colon, an image without z_m.
  CalibrationManifest m;
  m.path = "data set/range.yaml";
  m.model = "data set/start model.yaml";
  m.targets = "data set/targets/t: 1.csv";
  m.range_report = "/abs/range.json";
  m.hold = {RefineParam::H2, RefineParam::NodAngle};
  m.window_px = 9;
  m.pixel_sigma_px = 0.1 + 0.2;  // 0.30000000000000004
  m.survey_sigma_m = 1.0 / 3.0;
  m.range_sigma_m = 2.5e-3;
  m.plane_distance_sigma_m = 7e-4;
  m.samples_per_plane = 123;
  m.images.push_back({"data set/planes/p1.pcd", 1.6000000000000001, ""});
  m.images.push_back({"data set/planes/p2.pcd", std::numeric_limits<double>::quiet_NaN(), ""});
  m.images.push_back({"/elsewhere/p3.pcd", 0.1 * 3, ""});
  const std::string text = calibrationManifestYaml(m, "a header\nof two lines");
  EXPECT_EQ(text.rfind("# a header\n# of two lines\n", 0), 0u) << text;
  EXPECT_NE(text.find("start model.yaml"), std::string::npos) << text;
  EXPECT_EQ(text.find("data set/"), std::string::npos) << text;  // written relative to the manifest
  expectSameManifest(parseCalibrationManifest(text, m.path), m);

  // Defaults are left out, and a profile is written by name.
  CalibrationManifest d;
  d.path = "range.yaml";
  d.model = "perceptron5000-paper";
  const std::string dt = calibrationManifestYaml(d);
  EXPECT_EQ(dt.find("window_px"), std::string::npos) << dt;
  EXPECT_EQ(dt.find("hold"), std::string::npos) << dt;
  expectSameManifest(parseCalibrationManifest(dt, d.path), d);

  // A relative path outside the manifest's folder cannot be written relative to it.
  CalibrationManifest bad = d;
  bad.path = "a/range.yaml";
  bad.targets = "b/t.csv";
  EXPECT_THROW(calibrationManifestYaml(bad), InputError);
}

TEST(ManifestWriter, ValidationManifestRoundTripsThroughTheParser) {
  ValidationManifest v;
  v.path = "d/validation.yaml";
  v.start_model = "d/start.yaml";
  v.range_report = "d/range.json";
  v.refine_report = "d/refine.json";
  v.targets_report = "d/targets/targets.json";
  v.targets = "d/targets/targets.csv";
  v.thresholds.plane_rms_m = 0.0045;
  v.distance_threshold_m = 0.011;
  v.min_points = 500;
  ValidationImage a;
  a.file = "d/validation/room.range";
  a.planes = {{"floor", 470, 256, ""}, {"box10-px", 12, 3, ""}};
  a.angles = {{"floor", "box10-px", 89.99990000000001, ""}};
  ValidationImage b;
  b.file = "d/validation/other.range";
  b.auto_planes = true;
  v.images = {a, b};
  const ValidationManifest r = parseValidationManifest(validationManifestYaml(v, "header"), v.path);
  EXPECT_EQ(r.start_model, v.start_model);
  EXPECT_EQ(r.range_report, v.range_report);
  EXPECT_EQ(r.fov_report, "");
  EXPECT_EQ(r.refine_report, v.refine_report);
  EXPECT_EQ(r.targets_report, v.targets_report);
  EXPECT_EQ(r.targets, v.targets);
  EXPECT_EQ(r.thresholds.plane_rms_m, 0.0045);
  EXPECT_EQ(r.thresholds.angle_error_deg, v.thresholds.angle_error_deg);
  EXPECT_EQ(r.distance_threshold_m, 0.011);
  EXPECT_EQ(r.min_points, 500);
  ASSERT_EQ(r.images.size(), 2u);
  EXPECT_EQ(r.images[0].file, a.file);
  ASSERT_EQ(r.images[0].planes.size(), 2u);
  EXPECT_EQ(r.images[0].planes[1].id, "box10-px");
  EXPECT_EQ(r.images[0].planes[1].row, 12);
  EXPECT_EQ(r.images[0].planes[1].col, 3);
  ASSERT_EQ(r.images[0].angles.size(), 1u);
  EXPECT_EQ(r.images[0].angles[0].known_deg, 89.99990000000001);
  EXPECT_EQ(r.images[0].angles[0].b, "box10-px");
  EXPECT_TRUE(r.images[1].auto_planes);
  EXPECT_TRUE(r.images[1].angles.empty());
}
