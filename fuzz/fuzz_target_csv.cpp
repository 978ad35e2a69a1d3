// Targets CSV (header in any order, quoted fields, comments), then the in-image check against
// the paper's model and the CSV written back (calibrate fov / targets).
#include "calibration/Manifest.hpp"
#include "camera/ModelConfig.hpp"
#include "core/Error.hpp"
#include "fuzz/FuzzUtil.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const rangenav::ScannerParams model = rangenav::profile("perceptron5000-paper");
  const std::string text(reinterpret_cast<const char*>(data), size);
  RANGENAV_FUZZ_GUARD({
    const rangenav::TargetsCsv csv = rangenav::parseTargetsCsv(text, "targets.csv");
    rangenav::checkTargetsInImage(csv, model);
  });
  return 0;
}
