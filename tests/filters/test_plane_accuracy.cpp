// The mirror model against the simplified orthogonal model on a simulated plane (issue: a plane
// at a known pose, no noise): the mirror model recovers the plane to the quantization floor.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "camera/ConversionTable.hpp"
#include "camera/ModelConfig.hpp"
#include "core/Geometry.hpp"
#include "filters/PlaneExtraction.hpp"
#include "sim/Scene.hpp"
#include "sim/Simulator.hpp"

using namespace rangenav;

namespace {

struct Case {
  const char* profile;
  const char* yaml;
};

// A plane 3.2 m ahead, tilted 20 deg about y and 10 deg about x, in the scanner frame.
const char* kTiltedPlane = R"(name: tilted-plane
objects:
  - {type: plane, id: 1, reflectance: 0.5, point_m: [0.1, -0.05, 3.2], normal: [0.336824, -0.171010, -0.925854]}
)";

}  // namespace

TEST(PlaneAccuracy, MirrorModelReachesTheQuantizationFloorOrthogonalDoesNot) {
  for (const char* name : {"perceptron5000-paper", "segcomp-perceptron"}) {
    const ScannerParams mp = profile(name);
    ScannerParams op = mp;
    op.model = ModelKind::Orthogonal;
    const ScannerModel mirror(mp), ortho(op);
    const Scene scene = parseSceneYaml(kTiltedPlane, "tilted-plane");
    const SimResult sim = simulate(scene, mirror);  // no noise
    ASSERT_GT(sim.valid_pixels, 250000u);
    const Plane truth = scene.planarSurfacesInSensorFrame().at(0).second;

    std::vector<std::size_t> all;
    for (std::size_t i = 0; i < sim.image.size(); ++i)
      if (sim.image.valid[i]) all.push_back(i);
    const ExtractedPlane fm = refitPlane(ConversionTable(mirror).convert(sim.image), all);
    const ExtractedPlane fo = refitPlane(ConversionTable(ortho).convert(sim.image), all);

    Plane t = truth;
    if (t.normal.dot(fm.plane.normal) < 0) t.normal = -t.normal, t.d = -t.d;
    const double normal_err_deg = rad2deg(angleBetweenNormals(t.normal, fm.plane.normal));
    const double offset_err_m = fm.plane.d - t.d;

    // Independent prediction of the floor: rounding to integer range units leaves an error
    // uniform in [-delta/2, delta/2] along each ray; along the normal it shrinks by |n . d|.
    double ss = 0;
    for (auto i : all) {
      const PixelRay r = mirror.ray(static_cast<double>(i / mp.cols), static_cast<double>(i % mp.cols));
      const double c = t.normal.dot(r.direction);
      ss += mp.range_unit_m * mp.range_unit_m / 12.0 * c * c;
    }
    const double floor_m = std::sqrt(ss / all.size());
    std::printf("[ %s ] plane RMS: mirror %.4f mm (quantization floor %.4f mm), orthogonal %.4f mm; "
                "normal error %.5f deg, offset error %.4f mm\n",
                name, fm.stats.rms_m * 1e3, floor_m * 1e3, fo.stats.rms_m * 1e3, normal_err_deg, offset_err_m * 1e3);
    EXPECT_LT(normal_err_deg, 0.01) << name;
    EXPECT_LT(std::fabs(offset_err_m), 0.0005) << name;
    EXPECT_NEAR(fm.stats.rms_m, floor_m, 0.05 * floor_m) << name;
    // What is left above the floor is the model's systematic warp of the plane.
    const double warp_mirror = std::sqrt(std::max(0.0, fm.stats.rms_m * fm.stats.rms_m - floor_m * floor_m));
    const double warp_ortho = std::sqrt(std::max(0.0, fo.stats.rms_m * fo.stats.rms_m - floor_m * floor_m));
    std::printf("[ %s ] systematic warp: mirror %.4f mm, orthogonal %.4f mm; max residual mirror %.3f mm, "
                "orthogonal %.3f mm\n",
                name, warp_mirror * 1e3, warp_ortho * 1e3, fm.stats.max_m * 1e3, fo.stats.max_m * 1e3);
    EXPECT_GT(fo.stats.rms_m, 1.3 * fm.stats.rms_m) << name;
    EXPECT_LT(warp_mirror, 0.05e-3) << name;
    EXPECT_GT(warp_ortho, 0.4e-3) << name;
    EXPECT_GT(warp_ortho, 8 * warp_mirror) << name;
    EXPECT_LT(fm.stats.max_m, 0.5 * mp.range_unit_m * 1.01) << name;  // rounding never exceeds half a unit
    EXPECT_GT(fo.stats.max_m, 2.5 * fm.stats.max_m) << name;
  }
}
