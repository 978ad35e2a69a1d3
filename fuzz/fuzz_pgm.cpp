// Binary and ASCII PGM: io's range-image reader (8/16-bit) and mapping's map-image parser.
#include "core/Error.hpp"
#include "fuzz/FuzzUtil.hpp"
#include "io/RangeIO.hpp"
#include "mapping/MapIO.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = rangenav::fuzz::writeScratch("in.pgm", data, size);
  RANGENAV_FUZZ_GUARD(rangenav::readPgm(path, rangenav::RangeReadOptions{}));  // io (mapping has a readPgm too)
  RANGENAV_FUZZ_GUARD(rangenav::parsePgm(std::string(reinterpret_cast<const char*>(data), size), "in.pgm"));
  return 0;
}
