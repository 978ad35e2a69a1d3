// PCD in every encoding: our header parser and body checks (io/Detail.cpp), then PCL's reader
// through readRangePcd (range images) and readCloudPcd (clouds), as `rangenav info` does.
#include "core/Error.hpp"
#include "fuzz/FuzzUtil.hpp"
#include "io/CloudIO.hpp"
#include "io/RangeIO.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = rangenav::fuzz::writeScratch("in.pcd", data, size);
  RANGENAV_FUZZ_GUARD(rangenav::readRangePcd(path));
  RANGENAV_FUZZ_GUARD(rangenav::readCloudPcd(path));
  RANGENAV_FUZZ_GUARD(rangenav::describeFile(path));
  return 0;
}
