// Model YAML (camera model type, FOV, image size, range calibration): parsed, validated, and
// written back as YAML (the round trip `calibrate` does with the models it saves).
#include "camera/ModelConfig.hpp"
#include "core/Error.hpp"
#include "fuzz/FuzzUtil.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  RANGENAV_FUZZ_GUARD({
    const rangenav::ScannerParams p = rangenav::parseModelYaml(text, "model.yaml");
    (void)rangenav::modelToYaml(p);
  });
  return 0;
}
