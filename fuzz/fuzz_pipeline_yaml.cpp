// Pipeline YAML: structure (types, tags, inputs, cycles), then every stage created by name and
// its parameters parsed and configured (validatePipeline: `rangenav run --validate`).
#include "core/Error.hpp"
#include "fuzz/FuzzUtil.hpp"
#include "pipeline/Pipeline.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  RANGENAV_FUZZ_GUARD({
    const rangenav::Pipeline p = rangenav::parsePipeline(text, "pipeline.yaml");
    rangenav::RunOptions o;
    o.out_dir = rangenav::fuzz::scratchDir();
    rangenav::validatePipeline(p, o);
  });
  return 0;
}
