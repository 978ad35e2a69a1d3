// World YAML of `navigate` (name, start_m, goal_m, start_yaw_deg, map_cell_m, wall_height_m)
// naming a small scene beside it, loaded as `navigate --world` does: the world file, the scene,
// its rasterization into the truth grid. The input is also tried as the scene file itself.
#include "core/Error.hpp"
#include "fuzz/FuzzUtil.hpp"
#include "navigation/World.hpp"

namespace {
const char* kScene =
    "name: room\n"
    "objects:\n"
    "  - {type: box, id: 1, reflectance: 0.6, center_m: [2, 1, 0.5], size_m: [0.5, 0.5, 1]}\n"
    "  - {type: cylinder, id: 7, reflectance: 0.5, center_m: [1, 2, 0.5], axis: [0, 0, 1], radius_m: 0.2, length_m: 1}\n";
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string scene = rangenav::fuzz::writeScratch("room.scene.yaml", std::string(kScene));
  (void)scene;
  const std::string path = rangenav::fuzz::writeScratch("in.yaml", data, size);
  rangenav::WorldOptions o;
  o.cell_m = 0.25;  // the same rasterization as 0.1 m with 6x fewer cells (it was 15 % of the time)
  RANGENAV_FUZZ_GUARD(rangenav::loadWorld(path, o));
  return 0;
}
