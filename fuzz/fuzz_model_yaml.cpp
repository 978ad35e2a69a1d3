// Model YAML (camera model type, FOV, image size, range calibration): parsed, validated, and
// written back as YAML (the round trip `calibrate` does with the models it saves), which must
// parse again: a rangenav::Error on our own writer's output is a bug as well.
#include "camera/ModelConfig.hpp"
#include "core/Error.hpp"
#include "fuzz/FuzzUtil.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  rangenav::ScannerParams p;
  try {
    p = rangenav::parseModelYaml(text, "model.yaml");
  } catch (const rangenav::Error&) {
    return 0;
  }
  const std::string again = rangenav::modelToYaml(p);
  try {
    const rangenav::ScannerParams q = rangenav::parseModelYaml(again, "written.yaml");
    if (q.model != p.model || q.rows != p.rows || q.cols != p.cols || q.angle_step != p.angle_step ||
        q.range_bits != p.range_bits)
      rangenav::fuzz::fail("model YAML round trip changed the model kind, image size, angle step or range bits");
  } catch (const rangenav::Error& e) {
    rangenav::fuzz::fail(std::string("modelToYaml wrote a model parseModelYaml refuses: ") + e.what());
  }
  return 0;
}
