// demo: the main demo on the built-in calibration room.
//   simulate -> convert (mirror model) -> extract planes -> compare with the orthogonal model
//   -> print a summary and write out/room.range, out/room.pcd, out/room.truth.pcd, out/summary.json
#include <nlohmann/json.hpp>
#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>

#include "apps/Commands.hpp"
#include "apps/Console.hpp"
#include "camera/ConversionTable.hpp"
#include "camera/ModelConfig.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Format.hpp"
#include "core/Paths.hpp"
#include "core/Json.hpp"
#include "filters/PlaneExtraction.hpp"
#include "io/CloudIO.hpp"
#include "io/RangeIO.hpp"
#include "sim/Scene.hpp"
#include "sim/Simulator.hpp"

namespace rangenav::cli {

namespace {

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string describeLabel(const Scene& scene, std::uint32_t label) {
  const SceneObject* o = scene.objectOfLabel(label);
  if (!o) return "unlabelled";
  std::string s = toString(o->type) + " " + std::to_string(o->id);
  if (o->type == ShapeType::Box) {
    static const char* faces[] = {"+x", "-x", "+y", "-y", "+z", "-z"};
    s += " face " + std::string(faces[label - o->id]);
  }
  return s;
}

}  // namespace

void addDemoCommand(CLI::App& app) {
  struct Opts {
    std::string out = "out", model = "perceptron5000-paper", scene = "calibration-room";
    double noise_m = 0.002;
    std::uint64_t seed = 1;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = app.add_subcommand(
      "demo", "Simulate the built-in calibration room, convert it with the mirror model, fit its planes, and report");
  c->add_option("-o,--out,--output", o->out, "Output directory")->capture_default_str();
  c->add_option("--model", o->model, "Model YAML file or built-in profile")->capture_default_str();
  c->add_option("--scene", o->scene, "Scene YAML file or built-in scene")->capture_default_str();
  c->add_option("--noise-m", o->noise_m, "Gaussian range noise sigma [m]")->capture_default_str();
  c->add_option("--seed", o->seed, "Noise seed")->capture_default_str();
  c->callback([o]() {
    const auto t_start = std::chrono::steady_clock::now();
    ScannerParams mp = loadModel(o->model);
    mp.model = ModelKind::Mirror;
    const ScannerModel mirror(mp);
    ScannerParams op = mp;
    op.model = ModelKind::Orthogonal;
    const ScannerModel ortho(op);
    const Scene scene = loadScene(o->scene);

    // 1. Simulate.
    auto t0 = std::chrono::steady_clock::now();
    SimOptions so;
    so.noise_m = o->noise_m;
    so.seed = o->seed;
    const SimResult sim = simulate(scene, mirror, so);
    const double t_sim = seconds(t0);

    // 2. Convert with both models (lookup tables).
    t0 = std::chrono::steady_clock::now();
    const OrganizedCloud cloud = ConversionTable(mirror).convert(sim.image);
    const double t_convert = seconds(t0);
    const OrganizedCloud cloud_ortho = ConversionTable(ortho).convert(sim.image);

    // 3. Planes of the mirror-model cloud; the same pixels refitted under the orthogonal model.
    t0 = std::chrono::steady_clock::now();
    PlaneExtractionOptions po;
    po.distance_threshold_m = std::max(0.01, 5.0 * o->noise_m);
    const std::vector<ExtractedPlane> planes = extractPlanes(cloud, po);
    const double t_planes = seconds(t0);
    const auto truth_planes = scene.planarSurfacesInSensorFrame();

    nlohmann::json j;
    j["scene"] = scene.name;
    j["model"] = {{"profile", mp.profile}, {"rows", mp.rows}, {"cols", mp.cols}};
    j["noise_m"] = o->noise_m;
    j["seed"] = o->seed;
    j["image"] = {{"valid_pixels", sim.valid_pixels}, {"no_hit_pixels", sim.no_hit_pixels},
                  {"standoff_pixels", sim.standoff_pixels}, {"wrapped_pixels", sim.wrapped_pixels}};
    j["planes"] = nlohmann::json::array();
    textf("rangenav demo: scene '%s', %s mirror model, %dx%d, noise %.1f mm\n", scene.name.c_str(),
                mp.profile.empty() ? o->model.c_str() : mp.profile.c_str(), mp.rows, mp.cols, o->noise_m * 1e3);
    textf("  %zu valid pixels of %zu; %zu planes found\n\n", sim.valid_pixels, sim.image.size(), planes.size());
    textf("  %-5s %-22s %8s %12s %12s %11s %10s\n", "plane", "true surface", "points", "rms mirror", "rms ortho",
                "normal err", "offset err");
    std::vector<Eigen::Vector3d> normals_ortho;
    std::vector<std::uint32_t> labels;
    for (std::size_t k = 0; k < planes.size(); ++k) {
      const ExtractedPlane& p = planes[k];
      std::map<std::uint32_t, std::size_t> votes;
      for (auto i : p.indices) ++votes[sim.truth_label[i]];
      std::uint32_t label = 0;
      std::size_t best = 0;
      for (const auto& v : votes)
        if (v.second > best) best = v.second, label = v.first;
      labels.push_back(label);
      const ExtractedPlane po_fit = refitPlane(cloud_ortho, p.indices);
      normals_ortho.push_back(po_fit.plane.normal);
      nlohmann::json pj = {{"index", k},
                           {"label", label},
                           {"surface", describeLabel(scene, label)},
                           {"points", p.indices.size()},
                           {"label_agreement", double(best) / double(p.indices.size())},
                           {"normal", {p.plane.normal.x(), p.plane.normal.y(), p.plane.normal.z()}},
                           {"d_m", p.plane.d},
                           {"rms_m", {{"mirror", p.stats.rms_m}, {"orthogonal", po_fit.stats.rms_m}}},
                           {"max_m", {{"mirror", p.stats.max_m}, {"orthogonal", po_fit.stats.max_m}}}};
      double nerr = NAN, derr = NAN;
      for (const auto& tp : truth_planes) {
        if (tp.first != label) continue;
        Plane t = tp.second;
        if (t.normal.dot(p.plane.normal) < 0) t.normal = -t.normal, t.d = -t.d;
        nerr = rad2deg(angleBetweenNormals(t.normal, p.plane.normal));
        derr = p.plane.d - t.d;
        pj["normal_error_deg"] = nerr;
        pj["offset_error_m"] = derr;
      }
      j["planes"].push_back(pj);
      textf("  %-5zu %-22s %8zu %9.2f mm %9.2f mm %9.3f deg %7.2f mm\n", k, describeLabel(scene, label).c_str(),
                  p.indices.size(), p.stats.rms_m * 1e3, po_fit.stats.rms_m * 1e3, nerr, derr * 1e3);
    }

    // 4. Angles between every pair of planes: measured under both models against the truth.
    j["angles"] = nlohmann::json::array();
    textf("\n  %-9s %10s %14s %14s\n", "pair", "true", "mirror", "orthogonal");
    for (std::size_t a = 0; a < planes.size(); ++a) {
      for (std::size_t b = a + 1; b < planes.size(); ++b) {
        const double m = rad2deg(segcompAngle(planes[a].plane.normal, planes[b].plane.normal));
        const double oo = rad2deg(segcompAngle(normals_ortho[a], normals_ortho[b]));
        double t = NAN;
        const Plane* ta = nullptr;
        const Plane* tb = nullptr;
        for (const auto& tp : truth_planes) {
          if (tp.first == labels[a]) ta = &tp.second;
          if (tp.first == labels[b]) tb = &tp.second;
        }
        if (ta && tb) t = rad2deg(segcompAngle(ta->normal, tb->normal));
        j["angles"].push_back({{"a", a}, {"b", b}, {"known_deg", t},
                               {"measured_deg", {{"mirror", m}, {"orthogonal", oo}}}});
        textf("  %2zu - %-4zu %8.2f deg %10.3f deg %10.3f deg\n", a, b, t, m, oo);
      }
    }

    // 5. Outputs, all or nothing.
    CreatedDirectories created(o->out);  // removed again (if empty) when writing fails
    j["timings_s"] = {{"simulate", t_sim}, {"convert", t_convert}, {"planes", t_planes}, {"total", seconds(t_start)}};
    StagedOutputs outs;
    writeRangeImage(outs.stage(o->out + "/room.range"), sim.image);
    writeCloudPcd(outs.stage(o->out + "/room.pcd"), cloud);
    writeTruthPcd(outs.stage(o->out + "/room.truth.pcd"), sim.truth_xyz, sim.truth_label);
    writeFileAtomically(outs.stage(o->out + "/summary.json"), dumpJson(j) + "\n");
    outs.commit();
    created.keep();
    textf("\n  wrote %s/room.range, %s/room.pcd, %s/room.truth.pcd, %s/summary.json (%s)\n", o->out.c_str(),
          o->out.c_str(), o->out.c_str(), o->out.c_str(), formatDuration(seconds(t_start)).c_str());
    if (console().json) {
      j["outputs"] = {o->out + "/room.range", o->out + "/room.pcd", o->out + "/room.truth.pcd", o->out + "/summary.json"};
      j["seconds"] = seconds(t_start);
      std::printf("%s\n", dumpJson(j).c_str());
    }
  });
}

}  // namespace rangenav::cli
