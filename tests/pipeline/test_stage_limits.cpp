// Regression tests for issue 12 (hardening): stage parameters that set a loop bound or a grid
// size have a documented upper limit (docs/limits.md), checked at configure with an error that
// names the stage and the key.
#include <gtest/gtest.h>

#include <string>

#include "mapping/Grid2D.hpp"
#include "tests/pipeline/PipelineTestUtil.hpp"

namespace rangenav {
namespace {

using test::configError;

void expectLimit(const std::string& type, const std::string& bad, const std::string& ok, const std::string& key) {
  const std::string msg = configError(type, bad);
  EXPECT_NE(msg.find("key '" + key + "'"), std::string::npos) << type << " " << bad << ": " << msg;
  EXPECT_NE(msg.find("docs/limits.md"), std::string::npos) << msg;
  EXPECT_EQ(configError(type, ok), "") << type << " " << ok;
}

TEST(StageLimits, LoopBoundsAndGridSizesHaveAnUpperLimit) {
  expectLimit("filters.planes", "{max_iterations: 100001}", "{max_iterations: 100000}", "max_iterations");
  expectLimit("filters.planes", "{max_iterations: 2000000000}", "{max_iterations: 1}", "max_iterations");
  expectLimit("filters.planes", "{max_planes: 1001}", "{max_planes: 1000}", "max_planes");
  expectLimit("filters.outliers", "{mean_k: 1001}", "{mean_k: 1000}", "mean_k");
  // 2-D grid of mapping.occupancy: 100 m x 100 m at 1 cm is 10^8 cells (voxels: 10^8 x 1).
  expectLimit("mapping.occupancy",
              "{resolution_m: 0.01, min_m: [-50, -50, 0], max_m: [50, 50, 0.01], z_min_m: 0.001, z_max_m: 0.009, "
              "require_floor: false}",
              "{resolution_m: 0.02, min_m: [-50, -50, 0], max_m: [50, 50, 0.02], z_min_m: 0.001, z_max_m: 0.019, "
              "require_floor: false}",
              "resolution_m");
}

}  // namespace
}  // namespace rangenav
