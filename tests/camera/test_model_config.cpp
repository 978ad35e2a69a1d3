#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "camera/ModelConfig.hpp"
#include "core/Error.hpp"
#include "core/Geometry.hpp"

using namespace rangenav;

namespace {
std::string errorOf(const std::string& yaml) {
  try {
    parseModelYaml(yaml, "m.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(ModelConfig, ProfilesHaveThePaperNotesValues) {
  const ScannerParams a = profile("perceptron5000-paper");
  EXPECT_NEAR(rad2deg(a.h_fov_rad), 61.03, 1e-12);
  EXPECT_NEAR(rad2deg(a.v_fov_rad), 37.68, 1e-12);
  EXPECT_NEAR(rad2deg(a.h_offset_rad), -3.89, 1e-12);
  EXPECT_NEAR(rad2deg(a.v_offset_rad), -1.05, 1e-12);
  EXPECT_EQ(a.standoff_units, 656.0);
  EXPECT_EQ(a.range_unit_m, 0.0020644);
  EXPECT_EQ(a.angle_step, AngleStep::Intervals);
  EXPECT_NEAR(a.standoffDistance(), 1.3542464, 1e-9);
  EXPECT_NEAR(a.ambiguityInterval(), 8.4557824, 1e-9);
  const ScannerParams b = profile("segcomp-perceptron");
  EXPECT_NEAR(rad2deg(b.h_fov_rad), 51.65, 1e-12);
  EXPECT_NEAR(rad2deg(b.v_fov_rad), 36.73, 1e-12);
  EXPECT_EQ(b.standoff_units, 830.3);
  EXPECT_EQ(b.range_unit_m, 0.0020236);
  EXPECT_EQ(b.angle_step, AngleStep::Pixels);
  EXPECT_THROW(profile("nope"), ConfigError);
}

TEST(ModelConfig, ProfileFillsMissingKeys) {
  const ScannerParams p = parseModelYaml("profile: segcomp-perceptron\nh_fov_deg: 50\nmodel: orthogonal\n", "m.yaml");
  EXPECT_NEAR(rad2deg(p.h_fov_rad), 50.0, 1e-12);
  EXPECT_EQ(p.standoff_units, 830.3);
  EXPECT_EQ(p.model, ModelKind::Orthogonal);
}

TEST(ModelConfig, RoundTripThroughYaml) {
  for (const auto& name : profileNames()) {
    ScannerParams p = profile(name);
    p.model = ModelKind::AzimuthElevation;
    const ScannerParams q = parseModelYaml(modelToYaml(p), "m.yaml");
    EXPECT_EQ(q.model, p.model);
    EXPECT_EQ(q.rows, p.rows);
    EXPECT_NEAR(q.h_fov_rad, p.h_fov_rad, 1e-15);
    EXPECT_NEAR(q.v_offset_rad, p.v_offset_rad, 1e-15);
    EXPECT_EQ(q.standoff_units, p.standoff_units);
    EXPECT_EQ(q.range_unit_m, p.range_unit_m);
    EXPECT_EQ(q.l_m, p.l_m);
    EXPECT_EQ(q.angle_step, p.angle_step);
  }
}

TEST(ModelConfig, FullFileWithoutProfileAndDefaultL) {
  std::string y = modelToYaml(profile("segcomp-perceptron"));
  // drop the profile and l_m lines: l defaults to -h2
  std::string out;
  std::istringstream in(y);
  for (std::string line; std::getline(in, line);)
    if (line.rfind("profile:", 0) != 0 && line.rfind("l_m:", 0) != 0) out += line + "\n";
  const ScannerParams p = parseModelYaml(out, "m.yaml");
  EXPECT_EQ(p.l_m, -p.h2_m);
  EXPECT_TRUE(p.profile.empty());
}

TEST(ModelConfig, ErrorsNameTheKey) {
  EXPECT_NE(errorOf("profile: segcomp-perceptron\nh_fov_deg: 0\n").find("h_fov_deg"), std::string::npos);
  EXPECT_NE(errorOf("profile: segcomp-perceptron\nv_fov_deg: 180\n").find("v_fov_deg"), std::string::npos);
  EXPECT_NE(errorOf("profile: segcomp-perceptron\nrange_unit_m: 0\n").find("range_unit_m"), std::string::npos);
  EXPECT_NE(errorOf("profile: segcomp-perceptron\nrange_unit_m: -1\n").find("range_unit_m"), std::string::npos);
  EXPECT_NE(errorOf("profile: segcomp-perceptron\nrows: 1\n").find("rows"), std::string::npos);
  EXPECT_NE(errorOf("profile: segcomp-perceptron\ncols: 1\n").find("cols"), std::string::npos);
  EXPECT_NE(errorOf("profile: segcomp-perceptron\ncols: 1.5\n").find("cols"), std::string::npos);
  EXPECT_NE(errorOf("profile: segcomp-perceptron\nh_fov: 50\n").find("unknown key 'h_fov'"), std::string::npos);
  EXPECT_NE(errorOf("profile: segcomp-perceptron\nh_fov_deg: wide\n").find("h_fov_deg"), std::string::npos);
  EXPECT_NE(errorOf("profile: nope\n").find("profile"), std::string::npos);
  EXPECT_NE(errorOf("profile: segcomp-perceptron\nmodel: pinhole\n").find("model"), std::string::npos);
  EXPECT_NE(errorOf("profile: segcomp-perceptron\nangle_step: half\n").find("angle_step"), std::string::npos);
  EXPECT_NE(errorOf("rows: 512\n").find("missing key"), std::string::npos);
  EXPECT_NE(errorOf("rows: [1, 2\n").find("m.yaml"), std::string::npos);
  EXPECT_NE(errorOf("- 1\n- 2\n").find("map"), std::string::npos);
  // Line numbers are given.
  EXPECT_NE(errorOf("profile: segcomp-perceptron\nrows: 512\nbogus: 1\n").find("m.yaml:3"), std::string::npos);
}

TEST(ModelConfig, LoadModelTakesProfileNamesAndFiles) {
  EXPECT_EQ(loadModel("segcomp-perceptron").standoff_units, 830.3);
  EXPECT_THROW(loadModel("/nonexistent/model.yaml"), ConfigError);
  const std::string path = ::testing::TempDir() + "/rangenav_model_test.yaml";
  saveModelFile(profile("perceptron5000-paper"), path);
  EXPECT_EQ(loadModel(path).standoff_units, 656.0);
  EXPECT_THROW(loadModel(::testing::TempDir()), InputError);  // a directory
}

TEST(ModelConfig, ShippedModelFilesEqualTheBuiltInProfiles) {
  for (const auto& name : profileNames()) {
    const ScannerParams f = loadModelFile(std::string(RANGENAV_SOURCE_DIR) + "/configs/models/" + name + ".yaml");
    const ScannerParams p = profile(name);
    EXPECT_EQ(f.rows, p.rows);
    EXPECT_EQ(f.cols, p.cols);
    EXPECT_NEAR(f.h_fov_rad, p.h_fov_rad, 1e-15) << name;
    EXPECT_NEAR(f.v_fov_rad, p.v_fov_rad, 1e-15) << name;
    EXPECT_NEAR(f.h_offset_rad, p.h_offset_rad, 1e-15) << name;
    EXPECT_NEAR(f.v_offset_rad, p.v_offset_rad, 1e-15) << name;
    EXPECT_EQ(f.standoff_units, p.standoff_units);
    EXPECT_EQ(f.range_unit_m, p.range_unit_m);
    EXPECT_EQ(f.h1_m, p.h1_m);
    EXPECT_EQ(f.h2_m, p.h2_m);
    EXPECT_EQ(f.l_m, p.l_m);
    EXPECT_NEAR(f.facet_slope_rad, p.facet_slope_rad, 1e-15);
    EXPECT_NEAR(f.nod_angle_rad, p.nod_angle_rad, 1e-15);
    EXPECT_EQ(f.angle_step, p.angle_step);
    EXPECT_EQ(f.range_bits, p.range_bits);
  }
}

TEST(ModelConfig, EveryShippedModelFileIsABuiltInProfileAndNothingElse) {
  // The profiles are embedded from configs/models/*.yaml: the names are exactly those stems.
  std::vector<std::string> stems;
  for (const auto& e : std::filesystem::directory_iterator(std::string(RANGENAV_SOURCE_DIR) + "/configs/models"))
    if (e.path().extension() == ".yaml") stems.push_back(e.path().stem().string());
  std::sort(stems.begin(), stems.end());
  EXPECT_EQ(profileNames(), stems);
  for (const auto& name : stems) EXPECT_EQ(profile(name).profile, name);
  try {
    profile("no-such-profile");
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("perceptron5000-paper or segcomp-perceptron"), std::string::npos) << e.what();
  }
}
