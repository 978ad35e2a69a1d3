#include "core/Interrupt.hpp"

#include <atomic>
#include <csignal>

#include "core/Error.hpp"

namespace rangenav {

namespace {
std::atomic<int> g_stop{0};
static_assert(std::atomic<int>::is_always_lock_free, "requestStop must be async-signal-safe");
}  // namespace

void requestStop(int signal) noexcept {
  int none = 0;
  g_stop.compare_exchange_strong(none, signal);
}

int stopRequested() noexcept { return g_stop.load(std::memory_order_relaxed); }

void clearStopRequest() noexcept { g_stop.store(0); }

void throwIfStopRequested(const std::string& where) {
  const int s = stopRequested();
  if (s != 0) throw Interrupted(s, "interrupted by " + signalName(s) + (where.empty() ? "" : " " + where));
}

std::string signalName(int signal) {
  switch (signal) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    case SIGHUP: return "SIGHUP";
    case SIGQUIT: return "SIGQUIT";
    case SIGKILL: return "SIGKILL";
    default: return "signal " + std::to_string(signal);
  }
}

}  // namespace rangenav
