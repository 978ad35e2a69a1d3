// The simulator against independent computations on seeded synthetic scenes: raw range values,
// quantization, wrap and standoff, noise, dropout, ground truth, intensity and culling.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <set>

#include "camera/ConversionTable.hpp"
#include "camera/ModelConfig.hpp"
#include "core/Error.hpp"
#include "core/Geometry.hpp"
#include "sim/Simulator.hpp"

using namespace rangenav;

namespace {

/// A profile with an odd image size and no angle offsets, so that pixel (c, c) is exactly the
/// ray alpha = beta = 0 (the scanner z axis).
ScannerParams centred(const std::string& name, ModelKind kind = ModelKind::Mirror, int size = 513) {
  ScannerParams p = profile(name);
  p.rows = p.cols = size;
  p.h_offset_rad = p.v_offset_rad = 0.0;
  p.model = kind;
  return p;
}

/// A smaller image with the same fields of view (for the expensive comparisons).
ScannerParams small(const std::string& name, int size = 128) {
  ScannerParams p = profile(name);
  p.rows = p.cols = size;
  return p;
}

/// The true beam length of pixel i recomputed from the ray and the truth point: R = s + |p - p_n|.
double pathFromTruth(const ScannerModel& m, const SimResult& r, int row, int col) {
  const PixelRay ray = m.ray(row, col);
  const CloudPoint& q = r.truth_xyz.points[r.image.index(row, col)];
  return ray.internal_path_m + (Eigen::Vector3d(q.x, q.y, q.z) - ray.origin).norm();
}

const ModelKind kKinds[] = {ModelKind::Mirror, ModelKind::Orthogonal, ModelKind::AzimuthElevation};

}  // namespace

TEST(Simulator, OptionsAreValidated) {
  const Scene s = flatTargetScene(2.5);
  const ScannerModel m(small("segcomp-perceptron", 8));
  auto bad = [&](SimOptions o, const std::string& key) {
    try {
      simulate(s, m, o);
      ADD_FAILURE() << "no error for " << key;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  SimOptions o;
  o.noise_m = -0.1;
  bad(o, "noise_m");
  o = {};
  o.dropout = 1.5;
  bad(o, "dropout");
  o = {};
  o.intensity_supersample = 0;
  bad(o, "intensity_supersample");
  o = {};
  o.threads = 0;
  bad(o, "threads");
}

TEST(Simulator, FlatTargetCentrePixelRawRange) {
  for (const char* name : {"segcomp-perceptron", "perceptron5000-paper"}) {
    for (ModelKind kind : kKinds) {
      const ScannerModel m(centred(name, kind));
      const Simulator sim(m);
      const int c = 256;
      const double delta = m.params().range_unit_m, r0 = m.params().standoff_units;
      for (double d : {1.9, 2.5, 3.3, 4.4444, 6.1, 8.0}) {
        const SimResult r = sim.run(flatTargetScene(d));
        const std::size_t i = r.image.index(c, c);
        ASSERT_TRUE(r.image.valid[i]) << name << " d=" << d;
        EXPECT_EQ(r.image.range[i], std::round(d / delta - r0)) << name << " " << toString(kind) << " d=" << d;
        EXPECT_NEAR(r.truth_path_m[i], d, 1e-12);
        EXPECT_NEAR(r.truth_xyz.points[i].z, d, 1e-6);
        EXPECT_EQ(r.truth_label[i], 1u);
      }
    }
  }
}

TEST(Simulator, FlatTargetEveryPixelMatchesTheClosedForm) {
  // Plane z = d: t = (d - o_z) / d_z, R = s + t, r = round(R/delta - r0), under the real profiles.
  for (const auto& name : profileNames()) {
    const ScannerModel m(profile(name));
    const double d = 3.1, delta = m.params().range_unit_m, r0 = m.params().standoff_units;
    const SimResult r = simulate(flatTargetScene(d), m);
    EXPECT_EQ(r.image.rows, m.params().rows);
    EXPECT_EQ(r.image.cols, m.params().cols);
    EXPECT_EQ(r.image.range_type, SampleType::U16);
    EXPECT_EQ(r.valid_pixels, r.image.size());
    EXPECT_EQ(r.image.validCount(), r.image.size());
    std::size_t mismatches = 0;
    for (int row = 0; row < m.params().rows; ++row) {
      for (int col = 0; col < m.params().cols; ++col) {
        const PixelRay ray = m.ray(row, col);
        const double R = ray.internal_path_m + (d - ray.origin.z()) / ray.direction.z();
        mismatches += r.image.range[r.image.index(row, col)] != std::round(R / delta - r0);
      }
    }
    EXPECT_EQ(mismatches, 0u) << name;
  }
}

TEST(Simulator, QuantizationErrorIsUniformWithinHalfAUnit) {
  const Scene room = loadScene("calibration-room");
  for (const auto& name : profileNames()) {
    const ScannerModel m(profile(name));
    const SimResult r = simulate(room, m);
    const double delta = m.params().range_unit_m, r0 = m.params().standoff_units;
    ASSERT_GT(r.valid_pixels, 200000u);
    double sum = 0, sum2 = 0, worst = 0;
    std::size_t n = 0;
    for (int row = 0; row < r.image.rows; row += 3) {
      for (int col = 0; col < r.image.cols; col += 3) {
        const std::size_t i = r.image.index(row, col);
        if (!r.image.valid[i]) continue;
        const double R = pathFromTruth(m, r, row, col);   // float truth point: ~1e-6 m
        EXPECT_NEAR(R, r.truth_path_m[i], 1e-5);
        const double e = r.image.range[i] - (r.truth_path_m[i] / delta - r0);
        worst = std::max(worst, std::fabs(e));
        sum += e;
        sum2 += e * e;
        ++n;
      }
    }
    const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
    EXPECT_LE(worst, 0.5 + 1e-9) << name;
    EXPECT_NEAR(mean, 0.0, 0.01) << name;
    EXPECT_NEAR(sd, 1.0 / std::sqrt(12.0), 0.01) << name;  // uniform on [-0.5, 0.5]
  }
}

TEST(Simulator, WrapBeyondTheAmbiguityInterval) {
  for (const char* name : {"segcomp-perceptron", "perceptron5000-paper"}) {
    const ScannerModel m(centred(name));
    const auto& P = m.params();
    const double far = (P.standoff_units + 4095) * P.range_unit_m;
    const double d = far + 0.7;
    const SimResult r = simulate(flatTargetScene(d), m);
    EXPECT_EQ(r.wrapped_pixels, r.image.size()) << name;
    EXPECT_EQ(r.valid_pixels, r.image.size());
    const std::size_t c = r.image.index(256, 256);
    EXPECT_EQ(r.image.range[c], std::round(d / P.range_unit_m - P.standoff_units) - 4096.0);
    for (std::size_t i = 0; i < r.image.size(); ++i) {
      const double unwrapped = std::round(r.truth_path_m[i] / P.range_unit_m - P.standoff_units);
      ASSERT_GT(unwrapped, 4095.0);
      ASSERT_EQ(r.image.range[i], std::fmod(unwrapped, 4096.0));
      ASSERT_LT(r.image.range[i], 4096.0);
    }
  }
}

TEST(Simulator, StandoffAndTheReservedZero) {
  const ScannerModel m(centred("segcomp-perceptron"));
  const auto& P = m.params();
  const double standoff = P.standoff_units * P.range_unit_m;
  // Entirely nearer than the standoff: nothing valid.
  SimResult r = simulate(flatTargetScene(standoff - 0.5), m);
  EXPECT_EQ(r.standoff_pixels, r.image.size());
  EXPECT_EQ(r.image.validCount(), 0u);
  // Straddling it: each pixel is classified by its own beam length.
  r = simulate(flatTargetScene(standoff - 0.05), m);
  std::size_t near = 0, zero = 0;
  for (std::size_t i = 0; i < r.image.size(); ++i) {
    const double R = r.truth_path_m[i];
    const double q = std::round(R / P.range_unit_m - P.standoff_units);
    const bool expect_valid = R >= standoff && q != 0.0;
    near += R < standoff;
    zero += R >= standoff && q == 0.0;
    ASSERT_EQ(bool(r.image.valid[i]), expect_valid) << i;
    if (expect_valid) {
      ASSERT_EQ(r.image.range[i], q);
    }
  }
  EXPECT_GT(near, 0u);
  EXPECT_GT(r.valid_pixels, 0u);
  EXPECT_EQ(r.standoff_pixels, near);
  EXPECT_EQ(r.zero_pixels, zero);
  // Just beyond the standoff the centre quantizes to the reserved raw 0: invalid.
  r = simulate(flatTargetScene(standoff + 0.2 * P.range_unit_m), m);
  EXPECT_FALSE(r.image.valid[r.image.index(256, 256)]);
  EXPECT_GT(r.zero_pixels, 0u);
  EXPECT_EQ(r.no_hit_pixels + r.standoff_pixels + r.zero_pixels + r.dropout_pixels + r.valid_pixels, r.image.size());
}

TEST(Simulator, NoiseHasTheRequestedSigmaAndIsReproducible) {
  const ScannerModel m(profile("segcomp-perceptron"));
  const Simulator sim(m);
  const Scene s = flatTargetScene(4.0);
  const double delta = m.params().range_unit_m, r0 = m.params().standoff_units;
  for (double sigma : {0.004, 0.02}) {
    SimOptions o;
    o.noise_m = sigma;
    o.seed = 7;
    const SimResult a = sim.run(s, o);
    double sum = 0, sum2 = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < a.image.size(); ++i) {
      if (!a.image.valid[i]) continue;
      const double e = (a.image.range[i] + r0) * delta - a.truth_path_m[i];
      sum += e;
      sum2 += e * e;
      ++n;
    }
    ASSERT_GT(n, 250000u);
    const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
    // Noise before quantization: the variance adds delta^2/12.
    const double expected = std::sqrt(sigma * sigma + delta * delta / 12.0);
    EXPECT_NEAR(sd / expected, 1.0, 0.05) << sigma;
    EXPECT_NEAR(sd / expected, 1.0, 0.01) << sigma;  // 262k samples: much tighter than 5%
    EXPECT_NEAR(mean, 0.0, 5 * expected / std::sqrt(double(n)));
    // Reproducible for a seed, independent of threading; another seed differs.
    const SimResult b = sim.run(s, o);
    EXPECT_EQ(a.image.range, b.image.range);
    o.threads = 2;
    EXPECT_EQ(sim.run(s, o).image.range, a.image.range);
    o.seed = 8;
    EXPECT_NE(sim.run(s, o).image.range, a.image.range);
  }
}

TEST(Simulator, DropoutRateIsHonoured) {
  const ScannerModel m(profile("perceptron5000-paper"));
  for (double p : {0.05, 0.3}) {
    SimOptions o;
    o.dropout = p;
    o.seed = 11;
    const SimResult r = simulate(loadScene("calibration-room"), m, o);
    const double n = double(r.dropout_pixels + r.valid_pixels);
    const double rate = r.dropout_pixels / n;
    EXPECT_NEAR(rate, p, 5 * std::sqrt(p * (1 - p) / n)) << p;
    EXPECT_EQ(r.image.validCount(), r.valid_pixels);
    for (std::size_t i = 0; i < r.image.size(); ++i) {
      if (r.image.valid[i]) continue;
      ASSERT_EQ(r.image.range[i], 0.0);
      ASSERT_EQ(r.image.intensity[i], 0.0);
    }
  }
  SimOptions all;
  all.dropout = 1.0;
  EXPECT_EQ(simulate(flatTargetScene(3), m, all).image.validCount(), 0u);
}

TEST(Simulator, TruthLiesOnTheSurfaceAndOnTheRay) {
  // Every primitive, seen from a posed sensor.
  const Scene s = parseSceneYaml(
      "name: mix\nsensor: {position_m: [0.2, 0.1, -0.3], rpy_deg: [4, -6, 3]}\nobjects:\n"
      "  - {type: plane, id: 1, reflectance: 0.3, point_m: [0, 0, 6], normal: [0.1, 0.2, -1]}\n"
      "  - {type: box, id: 10, reflectance: 0.6, center_m: [-0.8, -0.4, 4], size_m: [0.6, 0.7, 0.8], rpy_deg: [10, 35, 5]}\n"
      "  - {type: sphere, id: 20, reflectance: 0.5, center_m: [0.8, 0.5, 4.5], radius_m: 0.4}\n"
      "  - {type: cylinder, id: 30, reflectance: 0.5, center_m: [0.9, -0.6, 3.5], axis: [0.2, 1, 0.3], radius_m: 0.25, length_m: 0.6}\n"
      "  - {type: disc, id: 40, reflectance: 0.95, center_m: [0, 0.6, 3.0], normal: [0, -0.3, -1], radius_m: 0.15}\n",
      "mix.yaml");
  const ScannerModel m(profile("perceptron5000-paper"));
  const SimResult r = simulate(s, m);
  std::map<std::uint32_t, Plane> planes;
  for (const auto& [label, plane] : s.planarSurfacesInSensorFrame()) planes[label] = plane;
  const Eigen::Isometry3d T_sw = s.T_world_sensor.inverse();
  const Eigen::Vector3d sphere_c = T_sw * Eigen::Vector3d(0.8, 0.5, 4.5);
  const Eigen::Vector3d cyl_c = T_sw * Eigen::Vector3d(0.9, -0.6, 3.5);
  const Eigen::Vector3d cyl_a = T_sw.linear() * Eigen::Vector3d(0.2, 1, 0.3).normalized();
  const Eigen::Vector3d disc_c = T_sw * Eigen::Vector3d(0, 0.6, 3.0);
  std::map<std::uint32_t, std::size_t> seen;
  for (int row = 0; row < r.image.rows; ++row) {
    for (int col = 0; col < r.image.cols; ++col) {
      const std::size_t i = r.image.index(row, col);
      const std::uint32_t l = r.truth_label[i];
      ASSERT_NE(l, 0u);  // the back plane closes the view
      ++seen[l];
      const PixelRay ray = m.ray(row, col);
      const Eigen::Vector3d p = ray.origin + (r.truth_path_m[i] - ray.internal_path_m) * ray.direction;
      const CloudPoint& q = r.truth_xyz.points[i];
      // The stored (float) truth point is this point on the pixel's ray.
      ASSERT_LT((Eigen::Vector3d(q.x, q.y, q.z) - p).norm(), 2e-6);
      ASSERT_LT((Eigen::Vector3d(q.x, q.y, q.z) - ray.origin).cross(ray.direction).norm(), 2e-6);
      if (l == 20) {
        ASSERT_NEAR((p - sphere_c).norm(), 0.4, 1e-9);
      } else if (l == 30) {
        const Eigen::Vector3d v = p - cyl_c;
        ASSERT_NEAR((v - v.dot(cyl_a) * cyl_a).norm(), 0.25, 1e-9);
        ASSERT_LE(std::fabs(v.dot(cyl_a)), 0.3 + 1e-9);
      } else {
        ASSERT_TRUE(planes.count(l)) << l;
        ASSERT_NEAR(planes.at(l).distance(p), 0.0, 1e-9) << l;
        if (l == 40) {
          ASSERT_LE((p - disc_c).norm(), 0.15 + 1e-9);
        }
      }
    }
  }
  for (std::uint32_t l : {1u, 20u, 30u, 40u}) EXPECT_GT(seen[l], 100u) << l;
  int box_faces = 0;
  for (std::uint32_t l = 10; l <= 15; ++l) box_faces += seen[l] > 100;
  EXPECT_GE(box_faces, 2);
  EXPECT_GT(seen[31] + seen[32], 0u);  // a cap of the tilted cylinder
}

TEST(Simulator, PoseOverrideMovesTheSensor) {
  // Moving the sensor 1 m back along its z axis is the same as the target 1 m farther away.
  const ScannerModel m(centred("segcomp-perceptron"));
  const Simulator sim(m);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0, 0, -1.0);
  const SimResult moved = sim.run(flatTargetScene(3.0), T);
  const SimResult farther = sim.run(flatTargetScene(4.0));
  EXPECT_EQ(moved.image.range, farther.image.range);
  // Turned 180 deg about y, the scanner sees nothing of a plane behind it.
  T = Eigen::Isometry3d::Identity();
  T.linear() = rotationFromRpy(0, deg2rad(180), 0);
  EXPECT_EQ(sim.run(flatTargetScene(3.0), T).no_hit_pixels, moved.image.size());
}

TEST(Simulator, ConversionTableOfTheSameModelRecoversTheTruth) {
  const Scene room = loadScene("calibration-room");
  for (const auto& name : profileNames()) {
    for (ModelKind kind : kKinds) {
      ScannerParams p = profile(name);
      p.model = kind;
      const ScannerModel m(p);
      const SimResult r = simulate(room, m);
      ASSERT_EQ(r.wrapped_pixels, 0u);
      const OrganizedCloud cloud = ConversionTable(m).convert(r.image);
      const double tol = m.params().range_unit_m / 2 * (1 + 1e-3) + 2e-6;  // + float round-off
      double worst = 0;
      for (std::size_t i = 0; i < cloud.size(); ++i) {
        if (!r.image.valid[i]) continue;
        const CloudPoint& a = cloud.points[i];
        const CloudPoint& t = r.truth_xyz.points[i];
        worst = std::max(worst, std::sqrt(double(a.x - t.x) * (a.x - t.x) + double(a.y - t.y) * (a.y - t.y) +
                                          double(a.z - t.z) * (a.z - t.z)));
      }
      EXPECT_LE(worst, tol) << name << " " << toString(kind);
      EXPECT_GT(worst, 0.4 * m.params().range_unit_m);  // quantization really is there
    }
  }
}

TEST(Simulator, BoxFaceLabels) {
  const ScannerModel m(centred("segcomp-perceptron"));
  const std::size_t c = std::size_t(256) * 513 + 256;
  auto labels = [&](const std::string& rpy) {
    const Scene s = parseSceneYaml(
        "name: b\nobjects:\n  - {type: box, id: 10, reflectance: 0.5, center_m: [0, 0, 4], size_m: [1, 1, 1], rpy_deg: " +
            rpy + "}\n",
        "b.yaml");
    const SimResult r = simulate(s, m);
    std::set<std::uint32_t> seen(r.truth_label.begin(), r.truth_label.end());
    return std::make_pair(r.truth_label[c], seen);
  };
  // Facing the scanner head-on: only the -z face (15) is visible; the side faces are edge-on
  // or face away.
  auto [centre, seen] = labels("[0, 0, 0]");
  EXPECT_EQ(centre, 15u);
  EXPECT_EQ(seen, (std::set<std::uint32_t>{0, 15}));
  // Yawed 90 deg about y: local +x points to -z, towards the scanner.
  std::tie(centre, seen) = labels("[0, 90, 0]");
  EXPECT_EQ(centre, 10u);
  // Pitched 90 deg about x: local +y points to +z... and local -y (13) faces the scanner.
  std::tie(centre, seen) = labels("[90, 0, 0]");
  EXPECT_EQ(centre, 13u);
  // Yawed 45: faces -z (15) and +x (10) both visible, split down the middle column.
  std::tie(centre, seen) = labels("[0, 45, 0]");
  EXPECT_EQ(seen, (std::set<std::uint32_t>{0, 10, 15}));
}

TEST(Simulator, BuiltinScenesCoverage) {
  for (const auto& name : profileNames()) {
    const ScannerModel m(profile(name));
    const Simulator sim(m);
    // calibration-room: every wall and the floor, and every box face that faces the scanner,
    // cover >= 2000 pixels; faces turned away get none; nothing wraps or hides in the standoff.
    const Scene room = loadScene("calibration-room");
    const SimResult r = sim.run(room);
    std::map<std::uint32_t, std::size_t> count;
    for (auto l : r.truth_label) ++count[l];
    EXPECT_EQ(r.valid_pixels, r.image.size()) << name;
    EXPECT_EQ(r.wrapped_pixels, 0u);
    double max_path = 0;
    for (double R : r.truth_path_m) max_path = std::max(max_path, R);
    EXPECT_LT(max_path, m.params().ambiguityInterval());
    for (const auto& [label, plane] : room.planarSurfacesInSensorFrame()) {
      const SceneObject* o = room.objectOfLabel(label);
      ASSERT_NE(o, nullptr);
      const bool faces_scanner = o->type == ShapeType::Plane || plane.d < 0.0;  // origin on the outer side
      if (faces_scanner) {
        EXPECT_GE(count[label], 2000u) << name << " label " << label;
      } else {
        EXPECT_EQ(count[label], 0u) << name << " label " << label;
      }
    }
    // target-board: every disc is seen.
    const Scene board = loadScene("target-board");
    const SimResult b = sim.run(board);
    std::map<std::uint32_t, std::size_t> bc;
    for (auto l : b.truth_label) ++bc[l];
    for (const auto& o : board.objects)
      if (o.type == ShapeType::Disc) {
        EXPECT_GE(bc[o.id], 20u) << name << " disc " << o.id;
      }
    // flat-target: the plane fills the image.
    EXPECT_EQ(sim.run(loadScene("flat-target")).valid_pixels, r.image.size());
  }
}

TEST(Simulator, IntensityIsReflectanceTimesCosine) {
  const ScannerModel m(small("perceptron5000-paper", 64));
  const Scene s = flatTargetScene(3.0);  // reflectance 0.5, normal along z
  for (int k : {1, 3}) {
    SimOptions o;
    o.intensity_supersample = k;
    const SimResult r = simulate(s, m, o);
    EXPECT_EQ(r.image.intensity_type, SampleType::U8);
    for (int row = 0; row < 64; row += 7) {
      for (int col = 0; col < 64; col += 5) {
        double sum = 0;
        for (int i = 0; i < k; ++i)
          for (int j = 0; j < k; ++j)
            sum += 255 * 0.5 * std::fabs(m.ray(row + (i + 0.5) / k - 0.5, col + (j + 0.5) / k - 0.5).direction.z());
        ASSERT_EQ(r.image.intensity[r.image.index(row, col)], std::round(sum / (k * k))) << row << " " << col;
      }
    }
  }
}

TEST(Simulator, SupersampledIntensityGivesDiscsSmoothEdges) {
  const ScannerModel m(profile("segcomp-perceptron"));
  const Simulator sim(m);
  const Scene board = loadScene("target-board");
  auto intermediate = [&](int k) {
    SimOptions o;
    o.intensity_supersample = k;
    const SimResult r = sim.run(board, o);
    std::size_t n = 0;
    for (std::size_t i = 0; i < r.image.size(); ++i) {
      const std::uint32_t l = r.truth_label[i];
      const bool disc_or_wall = l == 1 || (l >= 101 && l < 200);
      // Wall ~0.2*255, disc ~0.95*255: anything well between is a mixed pixel.
      if (disc_or_wall && r.image.intensity[i] > 90 && r.image.intensity[i] < 200) ++n;
    }
    return n;
  };
  EXPECT_EQ(intermediate(1), 0u);
  EXPECT_GT(intermediate(4), 35u * 10u);  // several edge pixels around each of the 35 discs
}

TEST(Simulator, CullingChangesNothing) {
  for (const char* name : {"segcomp-perceptron", "perceptron5000-paper"}) {
    const ScannerModel m(small(name, 160));
    const Simulator sim(m);
    for (const char* scene : {"calibration-room", "target-board"}) {
      const Scene s = loadScene(scene);
      SimOptions o;
      o.intensity_supersample = 3;
      const SimResult culled = sim.run(s, o);
      o.cull = false;
      const SimResult brute = sim.run(s, o);
      EXPECT_EQ(culled.truth_label, brute.truth_label) << name << " " << scene;
      EXPECT_EQ(culled.image.range, brute.image.range);
      EXPECT_EQ(culled.image.intensity, brute.image.intensity);
    }
  }
}

TEST(Simulator, CullingChangesNothingOnManySmallObjects) {
  // A seeded field of small primitives, about a pixel across, so that tile edges matter.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::string yaml = "name: confetti\nobjects:\n  - {type: plane, id: 1, reflectance: 0.2, point_m: [0, 0, 6], normal: [0, 0, 1]}\n";
  const char* types[] = {"sphere", "disc", "cylinder", "box"};
  std::uint32_t id = 10;
  for (int i = 0; i < 400; ++i) {
    const double z = 3.0 + 1.5 * (u(rng) + 1.0);
    const std::string c = "[" + std::to_string(0.45 * z * u(rng)) + ", " + std::to_string(0.32 * z * u(rng)) + ", " +
                          std::to_string(z) + "]";
    const std::string size = std::to_string(0.012 + 0.008 * u(rng));
    const std::string type = types[i % 4];
    yaml += "  - {type: " + type + ", id: " + std::to_string(id) + ", reflectance: 0.9, center_m: " + c;
    if (type == "sphere") yaml += ", radius_m: " + size;
    if (type == "disc") yaml += ", normal: [" + std::to_string(u(rng)) + ", 0.3, -1], radius_m: " + size;
    if (type == "cylinder") yaml += ", axis: [1, " + std::to_string(u(rng)) + ", 0.2], radius_m: " + size + ", length_m: 0.05";
    if (type == "box") yaml += ", size_m: [" + size + ", " + size + ", " + size + "], rpy_deg: [10, 20, 30]";
    yaml += "}\n";
    id += 10;
  }
  const Scene s = parseSceneYaml(yaml, "confetti.yaml");
  for (const char* name : {"segcomp-perceptron", "perceptron5000-paper"}) {
    const ScannerModel m(small(name, 160));
    const Simulator sim(m);
    SimOptions o;
    o.intensity_supersample = 4;
    const SimResult culled = sim.run(s, o);
    o.cull = false;
    const SimResult brute = sim.run(s, o);
    std::set<std::uint32_t> seen(culled.truth_label.begin(), culled.truth_label.end());
    EXPECT_GT(seen.size(), 100u);  // many of the small objects are hit
    EXPECT_EQ(culled.truth_label, brute.truth_label) << name;
    EXPECT_EQ(culled.image.intensity, brute.image.intensity) << name;
  }
}

TEST(Simulator, ScenesBuiltInCodeAreValidated) {
  Scene s = flatTargetScene(3.0);
  SceneObject box;
  box.type = ShapeType::Box;
  box.id = 1;  // overlaps the plane's label 1
  box.size_m = Eigen::Vector3d(1, 1, 1);
  box.T_world_object.translation() = Eigen::Vector3d(0, 0, 2);
  s.objects.push_back(box);
  const ScannerModel m(small("segcomp-perceptron", 8));
  EXPECT_THROW(simulate(s, m), ConfigError);
  s.objects.back().id = 2;
  EXPECT_NO_THROW(simulate(s, m));
  s.objects.back().size_m.x() = 0.0;
  EXPECT_THROW(simulate(s, m), ConfigError);
}
