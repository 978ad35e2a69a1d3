#pragma once
/// \file Console.hpp
/// What the command line prints besides results: the global --quiet, --verbose and --json
/// flags, progress lines for long verbs (on stderr, so stdout keeps only results) and timings.
#include <CLI/CLI.hpp>

#include <chrono>
#include <string>

#include "core/Progress.hpp"

namespace rangenav::cli {

enum class Verbosity { Quiet, Normal, Verbose };

struct ConsoleSettings {
  Verbosity verbosity = Verbosity::Normal;
  bool json = false;  ///< --json: results as one JSON document on stdout instead of text
};
/// The process-wide settings (set once by main from the global flags).
ConsoleSettings& console();

/// Adds --quiet/-q, --verbose/-v and --json to the top-level app. Every subcommand accepts them
/// too (the app falls through unknown options to its parent).
void addConsoleFlags(CLI::App& app);

/// A progress callback for `verb`: on a terminal one line rewritten in place (done/total, percent,
/// elapsed, estimated time left); otherwise a plain line at most every 10 % or 5 s; nothing with
/// --quiet. Lines go to stderr.
ProgressCallback progressPrinter(const std::string& verb);

/// printf to stdout, unless --json asked for the results as JSON instead.
void textf(const char* format, ...) __attribute__((format(printf, 1, 2)));
/// Prints `json_text` (one document) with --json; `text` otherwise.
void printResult(const std::string& text, const std::string& json_text);

/// With --verbose, prints "rangenav VERB: LABEL SECONDS" to stderr.
void verboseTiming(const std::string& verb, const std::string& label, double seconds);

/// `v` with three decimals ("12.345"), for lengths in metres (mm resolution).
std::string fixed3(double v);

/// Seconds with three significant digits: "0.956 s", "12.3 s", "71 s"; below 1 s in ms ("956 ms").
std::string formatDuration(double seconds);

}  // namespace rangenav::cli
