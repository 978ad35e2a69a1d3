// Validation manifest YAML of the quality report (reports, thresholds, images, planes, angles).
#include "calibration/Manifest.hpp"
#include "core/Error.hpp"
#include "fuzz/FuzzUtil.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  RANGENAV_FUZZ_GUARD(rangenav::parseValidationManifest(text, rangenav::fuzz::scratchDir() + "/validation.yaml"));
  return 0;
}
