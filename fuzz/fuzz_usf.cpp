// USF SegComp range images: io's readUsf on the bytes as a file (header, sizes, 32-bit words).
#include "core/Error.hpp"
#include "fuzz/FuzzUtil.hpp"
#include "io/RangeIO.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = rangenav::fuzz::writeScratch("in.range", data, size);
  RANGENAV_FUZZ_GUARD(rangenav::readUsf(path));
  RANGENAV_FUZZ_GUARD(rangenav::readRangeImage(path));  // format detection by content, then the reader it picks
  return 0;
}
