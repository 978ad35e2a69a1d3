// Regression tests for issue 12 (hardening) in the calibration commands: a target id with bytes
// that are not UTF-8 reaches the JSON report. Was: `calibrate fov --report` ended with exit 1
// (type_error.316) and wrote no report. The inputs are made here.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "camera/ModelConfig.hpp"
#include "camera/ScannerModel.hpp"
#include "core/Error.hpp"
#include "core/Limits.hpp"
#include "core/RangeImage.hpp"
#include "tests/support/CliTest.hpp"

using namespace rangenav;
using namespace rangenav::testsupport;

TEST(CalibrateHardening, FovReportWithANonUtf8TargetIdIsWritten) {
  const std::string d = freshDir("calhard_fov");
  // Five targets at known pixels, placed with the paper's profile at 4 m; one id holds 0xFF.
  const ScannerModel m(profile("perceptron5000-paper"));
  const std::vector<std::pair<double, double>> px = {{60, 60}, {60, 450}, {250, 250}, {450, 70}, {440, 440}};
  std::string csv = "id,x_m,y_m,z_m,row,col\n";
  for (std::size_t i = 0; i < px.size(); ++i) {
    const Eigen::Vector3d x = m.toPoint(px[i].first, px[i].second, m.rangeUnits(4.0));
    char buf[200];
    std::snprintf(buf, sizeof buf, ",%.6f,%.6f,%.6f,%.4f,%.4f\n", x.x(), x.y(), x.z(), px[i].first, px[i].second);
    csv += (i == 2 ? std::string("t\xff") : "t" + std::to_string(i)) + buf;
  }
  writeText(d + "/targets.csv", csv);
  const CliRun r = runCli("calibrate fov --model perceptron5000-paper --targets " + d + "/targets.csv -o " + d +
                          "/fov.yaml --report " + d + "/fov.json");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(slurp(d + "/fov.json"));  // valid UTF-8, or this throws
  const std::string text = j.dump();
  EXPECT_NE(text.find("t\xef\xbf\xbd"), std::string::npos) << text.substr(0, 400);  // 0xFF -> U+FFFD
  EXPECT_TRUE(exists(d + "/fov.yaml"));
}

TEST(CalibrateHardening, ModelImageSizeHasAPixelLimit) {
  // 65536 x 65536 passed the per-side check; every conversion table and image would then need
  // 4.3 G entries. rows x cols is now limited to kMaxImagePixels (docs/limits.md).
  try {
    parseModelYaml("profile: perceptron5000-paper\nrows: 65536\ncols: 65536\n", "big.yaml");
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("big.yaml"), std::string::npos) << m;
    EXPECT_NE(m.find("'cols'"), std::string::npos) << m;
    EXPECT_NE(m.find(std::to_string(kMaxImagePixels)), std::string::npos) << m;
  }
  EXPECT_NO_THROW(parseModelYaml("profile: perceptron5000-paper\nrows: 8192\ncols: 8192\n", "ok.yaml"));
}
