#pragma once
/// \file Console.hpp
/// What the command line prints besides results: the global --quiet, --verbose and --json
/// flags, progress lines for long verbs (on stderr, so stdout keeps only results) and timings.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <functional>
#include <string>

#include "core/Format.hpp"  // formatDuration: durations in ms or s, three significant digits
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
/// --quiet. With --verbose, each task that finishes (a verb may run several: "planes", "plots")
/// adds "rangenav VERB: TASK took DURATION". Lines go to stderr.
ProgressCallback progressPrinter(const std::string& verb);

/// Ends a progress line left open on a terminal (a verb that fails mid-way), so that what follows
/// (the error) starts on a line of its own. Nothing when no line is open.
void endProgressLine();

/// printf to stdout, unless --json asked for the results as JSON instead.
void textf(const char* format, ...) __attribute__((format(printf, 1, 2)));
/// Prints `json_text` (one document) with --json; `text` otherwise.
void printResult(const std::string& text, const std::string& json_text);

/// A verb's result as JSON, keys in the order the text names them.
using ResultJson = nlohmann::ordered_json;
/// Turns a verb's result JSON into its text output.
using ResultText = std::function<std::string(const ResultJson&)>;
/// The one printer of a verb's result: with --json the document `j` (dumpJson, one line per key),
/// else text(j). The text is made from the JSON itself, so the two carry the same numbers.
void printResult(const ResultJson& j, const ResultText& text);
/// As printResult, but onto stderr (for a verb whose standard output holds data, e.g. `convert -o -`).
void printResultToStderr(const ResultJson& j, const ResultText& text);
/// The text of `j` as printResult would print it (text(j) or the JSON document).
std::string resultString(const ResultJson& j, const ResultText& text);

/// snprintf into a std::string.
std::string strf(const char* format, ...) __attribute__((format(printf, 1, 2)));
/// A JSON number as a double; NaN for null (dumpJson writes NaN and infinities as null).
double num(const ResultJson& v);
/// A JSON value that is NaN as null, otherwise the number (what dumpJson would write anyway, kept explicit).
ResultJson numOrNull(double v);

/// With --verbose, prints "rangenav VERB: LABEL SECONDS" to stderr.
void verboseTiming(const std::string& verb, const std::string& label, double seconds);

/// `v` with three decimals ("12.345"), for lengths in metres (mm resolution).
std::string fixed3(double v);

}  // namespace rangenav::cli
