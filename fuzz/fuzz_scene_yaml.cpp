// Scene YAML of the simulator (objects, poses, sizes, sensor pose), then the scene validated.
#include "core/Error.hpp"
#include "fuzz/FuzzUtil.hpp"
#include "sim/Scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  RANGENAV_FUZZ_GUARD({
    const rangenav::Scene s = rangenav::parseSceneYaml(text, "scene.yaml");
    rangenav::validate(s, "scene.yaml");
  });
  return 0;
}
