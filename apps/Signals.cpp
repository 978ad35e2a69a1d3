// SIGINT and SIGTERM. The handler does only async-signal-safe work: it records the request
// (core/Interrupt.hpp, a lock-free atomic) and wakes a watcher thread through a pipe. Verbs that
// stop cleanly at safe points (run and batch: between stages and inputs) call
// stopCooperatively(); for every other verb, and on a second signal, the watcher (an ordinary
// thread, free to lock and allocate) removes this process's unfinished temporaries, prints one
// line and ends the process with status 128 + signal.
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <string>
#include <thread>

#include "apps/Commands.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Interrupt.hpp"

namespace rangenav::cli {

namespace {

int g_wake[2] = {-1, -1};
std::atomic<bool> g_cooperative{false};

extern "C" void onStopSignal(int signal) {
  const int saved = errno;
  requestStop(signal);
  const unsigned char b = static_cast<unsigned char>(signal);
  if (g_wake[1] >= 0) {
    const ssize_t n = ::write(g_wake[1], &b, 1);
    (void)n;
  }
  errno = saved;
}

void watch() {
  int signals = 0;
  for (;;) {
    unsigned char b = 0;
    const ssize_t n = ::read(g_wake[0], &b, 1);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    if (++signals == 1 && g_cooperative.load()) continue;  // the verb stops at its next safe point
    const int signal = b;
    const std::size_t removed = removeTemporariesForExit();
    const std::string line = "rangenav: interrupted by " + signalName(signal) +
                             (removed ? " (" + std::to_string(removed) + " unfinished files removed)" : std::string()) + "\n";
    const ssize_t w = ::write(STDERR_FILENO, line.data(), line.size());
    (void)w;
    ::_exit(128 + signal);
  }
}

}  // namespace

void installSignalHandlers() {
  if (::pipe2(g_wake, O_CLOEXEC) != 0) return;  // no watcher: the default actions stay
  std::thread(watch).detach();
  for (const int s : {SIGINT, SIGTERM}) {
    struct sigaction old {};
    if (::sigaction(s, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;  // ignored by our parent (nohup, &): keep
    struct sigaction sa {};
    sa.sa_handler = onStopSignal;
    ::sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    ::sigaction(s, &sa, nullptr);
  }
}

void stopCooperatively() { g_cooperative.store(true); }

int testSignalAfterFirstInput() {
  const char* v = std::getenv("RANGENAV_TEST_SIGNAL_AFTER_FIRST_INPUT");
  if (!v || !*v) return 0;
  const std::string s = v;
  if (s == "TERM") return SIGTERM;
  if (s == "INT") return SIGINT;
  if (s == "KILL") return SIGKILL;
  throw InputError("RANGENAV_TEST_SIGNAL_AFTER_FIRST_INPUT='" + s + "': expected TERM, INT or KILL (a test hook)");
}

}  // namespace rangenav::cli
