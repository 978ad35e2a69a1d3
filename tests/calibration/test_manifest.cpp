// Calibration manifests, targets CSV and validation manifests: what is accepted, and that every
// rejection names file:line:column and says what was expected.
#include <gtest/gtest.h>

#include <cmath>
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
  expectError<ConfigError>([] { parseValidationManifest("images:\n  - file: a.range\n    planes: some\n", "V.yaml"); },
                           {"V.yaml:3:13", "'auto'"});
  expectError<ConfigError>([] { parseValidationManifest("images: []\n", "V.yaml"); }, {"V.yaml:1:9", "non-empty"});
  expectError<ConfigError>([] { parseValidationManifest("thresholds: {plane_rms: 1}\nimages: []\n", "V.yaml"); },
                           {"V.yaml:1:14", "unknown key 'plane_rms'"});
}
