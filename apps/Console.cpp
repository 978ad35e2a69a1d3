#include "apps/Console.hpp"

#include "core/Json.hpp"

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>
#include <memory>
#include <mutex>

namespace rangenav::cli {

ConsoleSettings& console() {
  static ConsoleSettings s;
  return s;
}

void addConsoleFlags(CLI::App& app) {
  app.fallthrough();
  auto* q = app.add_flag_callback("-q,--quiet", [] { console().verbosity = Verbosity::Quiet; },
                                  "No progress lines (results and errors only)");
  auto* v = app.add_flag_callback("-v,--verbose", [] { console().verbosity = Verbosity::Verbose; },
                                  "Timings of the steps on stderr");
  q->excludes(v);
  app.add_flag_callback("--json", [] { console().json = true; },
                        "Print results as one JSON document (the same content as the text)");
}

std::string fixed3(double v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}


namespace {
std::atomic<bool> progress_line_open{false};  ///< a terminal line without its newline yet
}  // namespace

void endProgressLine() {
  if (progress_line_open.exchange(false)) {
    std::fputc('\n', stderr);
    std::fflush(stderr);
  }
}

ProgressCallback progressPrinter(const std::string& verb) {
  if (console().verbosity == Verbosity::Quiet) return {};
  struct State {
    std::mutex m;
    std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
    double last_print_s = -1e9;
    int last_decile = -1;
    bool tty = isatty(STDERR_FILENO) != 0;
    std::size_t last_len = 0;
    std::string task;           ///< the task of the last call
    double task_start_s = 0.0;  ///< when that task began: the previous task's last call [s]
    double last_call_s = 0.0;   ///< [s]
  };
  auto st = std::make_shared<State>();
  return [st, verb](const Progress& p) {
    std::lock_guard<std::mutex> lock(st->m);
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - st->start).count();
    const bool finished = p.total > 0 && p.done >= p.total;
    if (p.task != st->task) {
      st->task = p.task;
      st->task_start_s = st->last_call_s;
    }
    st->last_call_s = t;
    std::string line = "rangenav " + verb + ": " + (p.task.empty() || p.task == verb ? "" : p.task + " ");
    line += std::to_string(p.done);
    if (p.total > 0) {
      char pct[16];
      std::snprintf(pct, sizeof pct, " (%.0f %%)", 100.0 * static_cast<double>(p.done) / static_cast<double>(p.total));
      line += "/" + std::to_string(p.total) + pct;
    }
    line += ", " + formatDuration(t);
    if (p.total > 0 && p.done > 0 && !finished)
      line += ", about " + formatDuration(t / static_cast<double>(p.done) * static_cast<double>(p.total - p.done)) +
              " left";
    if (!p.item.empty()) line += " - " + p.item;
    if (st->tty) {
      std::string padded = line;
      if (padded.size() < st->last_len) padded.append(st->last_len - padded.size(), ' ');
      st->last_len = line.size();
      std::fprintf(stderr, "\r%s%s", padded.c_str(), finished ? "\n" : "");
      progress_line_open = !finished;
    } else {
      const int decile = p.total > 0 ? static_cast<int>(10 * p.done / p.total) : -1;
      if (!finished && decile == st->last_decile && t - st->last_print_s < 5.0) return;
      st->last_decile = decile;
      st->last_print_s = t;
      std::fprintf(stderr, "%s\n", line.c_str());
    }
    if (finished && console().verbosity == Verbosity::Verbose && !p.task.empty() && p.task != verb)
      std::fprintf(stderr, "rangenav %s: %s took %s\n", verb.c_str(), p.task.c_str(),
                   formatDuration(t - st->task_start_s).c_str());
    std::fflush(stderr);
  };
}

void textf(const char* format, ...) {
  if (console().json) return;
  va_list args;
  va_start(args, format);
  std::vprintf(format, args);
  va_end(args);
}

void printResult(const std::string& text, const std::string& json_text) {
  if (console().json) std::printf("%s\n", json_text.c_str());
  else std::fputs(text.c_str(), stdout);
  std::fflush(stdout);
}

void printResult(const ResultJson& j, const ResultText& text) {
  std::fputs(resultString(j, text).c_str(), stdout);
  std::fflush(stdout);
}

void printResultToStderr(const ResultJson& j, const ResultText& text) {
  std::fputs(resultString(j, text).c_str(), stderr);
  std::fflush(stderr);
}

std::string resultString(const ResultJson& j, const ResultText& text) {
  return console().json ? dumpJson(j) + "\n" : text(j);
}

std::string strf(const char* format, ...) {
  va_list args;
  va_start(args, format);
  va_list copy;
  va_copy(copy, args);
  const int n = std::vsnprintf(nullptr, 0, format, copy);
  va_end(copy);
  std::string out(n > 0 ? static_cast<std::size_t>(n) : 0, '\0');
  if (n > 0) std::vsnprintf(out.data(), out.size() + 1, format, args);
  va_end(args);
  return out;
}

double num(const ResultJson& v) {
  return v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN();
}

ResultJson numOrNull(double v) { return std::isfinite(v) ? ResultJson(v) : ResultJson(nullptr); }

void verboseTiming(const std::string& verb, const std::string& label, double seconds) {
  if (console().verbosity != Verbosity::Verbose) return;
  std::fprintf(stderr, "rangenav %s: %s %s\n", verb.c_str(), label.c_str(), formatDuration(seconds).c_str());
}

}  // namespace rangenav::cli
