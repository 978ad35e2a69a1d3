// Calibration manifest YAML (model, plane images with z_m, targets, sigmas, hold list).
#include "calibration/Manifest.hpp"
#include "core/Error.hpp"
#include "fuzz/FuzzUtil.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  RANGENAV_FUZZ_GUARD(rangenav::parseCalibrationManifest(text, rangenav::fuzz::scratchDir() + "/calibration.yaml"));
  return 0;
}
