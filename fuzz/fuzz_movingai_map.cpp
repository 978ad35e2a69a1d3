// MovingAI benchmark map (type / height / width / map header, then the rows), then the world
// built from it as `navigate --world x.map` does.
#include "core/Error.hpp"
#include "fuzz/FuzzUtil.hpp"
#include "mapping/MapIO.hpp"
#include "navigation/World.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  RANGENAV_FUZZ_GUARD({
    const rangenav::Grid2D g = rangenav::parseMovingAiMap(text, "in.map", 0.25);
    rangenav::WorldOptions o;
    o.cell_m = 0.25;
    (void)rangenav::worldFromMap(g, rangenav::WorldSource::MovingAi, o, "in.map");
  });
  return 0;
}
