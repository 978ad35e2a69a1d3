// Targets CSV (header in any order, quoted fields, comments), then the in-image check against
// the paper's model, and the round trip of `calibrate fov` / `targets`: the CSV our writer makes
// from the parsed targets must parse back to the same targets.
#include <cmath>

#include "calibration/Manifest.hpp"
#include "camera/ModelConfig.hpp"
#include "core/Error.hpp"
#include "fuzz/FuzzUtil.hpp"

namespace {
bool same(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const rangenav::ScannerParams model = rangenav::profile("perceptron5000-paper");
  const std::string text(reinterpret_cast<const char*>(data), size);
  rangenav::TargetsCsv csv;
  try {
    csv = rangenav::parseTargetsCsv(text, "targets.csv");
  } catch (const rangenav::Error&) {
    return 0;
  }
  RANGENAV_FUZZ_GUARD(rangenav::checkTargetsInImage(csv, model));
  // Round trip: a rangenav::Error here is a bug too (our writer wrote what our parser refuses).
  std::string again;
  try {
    again = rangenav::targetsCsvText(csv.targets, csv.has_ranges);
  } catch (const rangenav::InputError&) {
    return 0;  // an id the writer refuses (it would not read back the same, e.g. '#a' first on a line)
  }
  rangenav::TargetsCsv back;
  try {
    back = rangenav::parseTargetsCsv(again, "written.csv");
  } catch (const rangenav::Error& e) {
    rangenav::fuzz::fail(std::string("targetsCsvText wrote a CSV parseTargetsCsv refuses: ") + e.what());
  }
  if (back.targets.size() != csv.targets.size() || back.has_ranges != csv.has_ranges)
    rangenav::fuzz::fail("targets CSV round trip changed the number of targets or the range column");
  for (std::size_t i = 0; i < csv.targets.size(); ++i) {
    const rangenav::FovTarget& a = csv.targets[i];
    const rangenav::FovTarget& b = back.targets[i];
    if (a.id != b.id || !same(a.position_m.x(), b.position_m.x()) || !same(a.position_m.y(), b.position_m.y()) ||
        !same(a.position_m.z(), b.position_m.z()) || !same(a.row, b.row) || !same(a.col, b.col) ||
        (csv.has_ranges && !same(a.range_units, b.range_units)))
      rangenav::fuzz::fail("targets CSV round trip changed target " + std::to_string(i) + " ('" + a.id + "')");
  }
  return 0;
}
