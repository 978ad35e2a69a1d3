#pragma once
/// \file Progress.hpp
/// Progress of long work, reported through a callback: libraries never print, the command line
/// decides what to show (a line on a terminal, plain lines in a log, nothing with --quiet).
#include <cstddef>
#include <functional>
#include <string>

namespace rangenav {

struct Progress {
  std::string task;       ///< what is being done ("navigate-suite", "report: angles")
  std::size_t done = 0;   ///< units finished
  std::size_t total = 0;  ///< units in all (0 when unknown)
  std::string item;       ///< the unit just finished ("corner / optimistic"), may be empty
};

/// Called after each unit of work; may be empty. Called from the thread doing the work.
using ProgressCallback = std::function<void(const Progress&)>;

/// Calls `cb` if it is set.
inline void report(const ProgressCallback& cb, const Progress& p) {
  if (cb) cb(p);
}

}  // namespace rangenav
