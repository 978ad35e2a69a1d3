// ROS map_server map: the YAML (image, resolution, origin, thresholds, negate, mode) and its PGM,
// one input holding both (YAML, then the marker line "--- pgm ---\n", then the PGM bytes); read
// as `navigate --world map.yaml` does, up to the truth grid of the world.
#include "core/Error.hpp"
#include "fuzz/FuzzUtil.hpp"
#include "mapping/MapIO.hpp"
#include "navigation/World.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const rangenav::fuzz::Split parts = rangenav::fuzz::splitAt(data, size, "--- pgm ---\n");
  rangenav::fuzz::writeScratch("map.pgm", parts.second);
  const std::string yaml = rangenav::fuzz::writeScratch("map.yaml", parts.first);
  RANGENAV_FUZZ_GUARD(rangenav::readRosMap(yaml));
  rangenav::WorldOptions o;
  o.cell_m = 0.05;
  RANGENAV_FUZZ_GUARD(rangenav::loadWorld(yaml, o));
  return 0;
}
