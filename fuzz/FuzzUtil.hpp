#pragma once
/// \file FuzzUtil.hpp
/// Shared pieces of the libFuzzer targets. Each target feeds the bytes to one parser exactly as
/// the CLI would (through a file when the parser reads files) and accepts only rangenav errors:
/// any other exception (std::bad_alloc, std::length_error, a YAML or JSON library exception) is a
/// bug, because the CLI would report it as "internal error" with exit 1. It escapes the target,
/// and libFuzzer reports it as a crash, as it does sanitizer reports, timeouts and allocations
/// beyond -malloc_limit_mb.
#include <cstddef>
#include <cstdint>
#include <string>

namespace rangenav::fuzz {

/// A folder private to this process, created on first use under $RANGENAV_FUZZ_TMPDIR, else
/// /dev/shm when writable, else $TMPDIR or /tmp; removed at a normal exit.
const std::string& scratchDir();

/// Writes `size` bytes to scratchDir()/name (replacing it) and returns the path.
std::string writeScratch(const std::string& name, const std::uint8_t* data, std::size_t size);
std::string writeScratch(const std::string& name, const std::string& bytes);

/// The input split at the first occurrence of `marker`: (before, after); no marker: (all, "").
struct Split {
  std::string first, second;
};
Split splitAt(const std::uint8_t* data, std::size_t size, const std::string& marker);

/// A property of the parser that failed (a writer's output the paired parser rejects, a round
/// trip that changes a value): prints `what` and aborts, which libFuzzer reports as a crash.
[[noreturn]] void fail(const std::string& what);

}  // namespace rangenav::fuzz

/// Runs `body`; swallows rangenav::Error (a clean one-line error for the user), lets anything
/// else escape to libFuzzer.
#define RANGENAV_FUZZ_GUARD(body) \
  try {                           \
    body;                         \
  } catch (const rangenav::Error&) {  \
  }
