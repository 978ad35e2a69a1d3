/// \file Display.cpp
/// ensureDisplay(): a reachable X server for VTK, starting a private Xvfb when DISPLAY is unset.
#include "viz/Display.hpp"

#include <X11/Xlib.h>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <mutex>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include "core/Error.hpp"

namespace rangenav::viz {
namespace {

bool canConnect(const std::string& display) {
  Display* d = XOpenDisplay(display.c_str());
  if (d == nullptr) return false;
  XCloseDisplay(d);
  return true;
}

/// The Xvfb this process started; its destructor (at exit) stops it.
struct OwnXvfb {
  pid_t pid = -1;
  std::string display;
  ~OwnXvfb() { stop(); }
  void stop() {
    if (pid <= 0) return;
    ::kill(pid, SIGTERM);
    int status = 0;
    bool gone = false;
    for (int i = 0; i < 200 && !gone; ++i) {  // up to 2 s for a clean shutdown
      if (::waitpid(pid, &status, WNOHANG) == pid) gone = true;
      else std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (!gone) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
    }
    pid = -1;
    display.clear();
  }
};

std::mutex g_mutex;
OwnXvfb g_xvfb;
bool g_ready = false;
DisplayInfo g_info;

std::string errnoText() { return std::strerror(errno); }

/// Reaps the child if it has exited; returns a description of how it ended, or "" if alive.
std::string exitedHow(pid_t pid) {
  int status = 0;
  if (::waitpid(pid, &status, WNOHANG) != pid) return "";
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return "was killed by signal " + std::to_string(WTERMSIG(status));
  return "stopped";
}

/// Starts Xvfb with -displayfd (Xvfb picks a free display number and writes it to the pipe once
/// it accepts connections). Returns the display (":N") and sets g_xvfb.
std::string startXvfb(const DisplayOptions& o) {
  const std::string what = "Xvfb (" + o.xvfb_path + ")";
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw IoError(what + ": cannot create a pipe (" + errnoText() + ")");
  const int devnull = ::open("/dev/null", O_RDWR | O_CLOEXEC);
  if (devnull < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw IoError(what + ": cannot open /dev/null (" + errnoText() + ")");
  }
  // Everything the child needs is prepared before fork (only async-signal-safe calls after it).
  const std::string fd_text = std::to_string(fds[1]);
  std::vector<std::string> args = {o.xvfb_path, "-displayfd", fd_text, "-nolisten", "tcp",
                                   "-screen",   "0",          "2048x2048x24", "-noreset"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  // The server dies with its parent only if the parent is the main thread (PR_SET_PDEATHSIG
  // follows the forking thread, and a worker thread may end long before the process).
  const bool main_thread = ::syscall(SYS_gettid) == ::getpid();
  const pid_t parent = ::getpid();

  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    ::close(devnull);
    throw IoError(what + ": cannot fork (" + errnoText() + ")");
  }
  if (pid == 0) {
    if (main_thread) {
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != parent) ::_exit(127);
    }
    ::setpgid(0, 0);  // its own process group: a terminal's Ctrl-C reaches us, we stop it
    ::dup2(devnull, 0);
    ::dup2(devnull, 1);
    ::dup2(devnull, 2);
    ::fcntl(fds[1], F_SETFD, 0);  // the write end survives exec
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  ::close(fds[1]);
  ::close(devnull);
  g_xvfb.pid = pid;

  // Read the display number (digits then a newline) within the timeout.
  std::string number;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.start_timeout_s);
  std::string failure;
  while (true) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      failure = "did not accept connections within " + std::to_string(o.start_timeout_s) + " s";
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(left.count()));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) continue;
    char buf[32];
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {  // EOF: the server ended (or never started)
      for (int i = 0; i < 100 && failure.empty(); ++i) {
        failure = exitedHow(pid);
        if (failure.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      if (failure.empty()) failure = "closed its display pipe without naming a display";
      else g_xvfb.pid = -1;
      break;
    }
    number.append(buf, static_cast<std::size_t>(n));
    if (number.find('\n') != std::string::npos) break;
  }
  ::close(fds[0]);
  if (failure.empty()) {
    number = number.substr(0, number.find('\n'));
    if (number.empty() || number.find_first_not_of("0123456789") != std::string::npos)
      failure = "reported display '" + number + "', expected a number";
  }
  if (!failure.empty()) {
    g_xvfb.stop();
    throw IoError(what + " " + failure + "; rendering needs an X server (set DISPLAY, or check the Xvfb installation)");
  }
  const std::string display = ":" + number;
  g_xvfb.display = display;
  return display;
}

}  // namespace

DisplayInfo ensureDisplay(const DisplayOptions& options) {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g_ready) return g_info;
  const char* env = std::getenv("DISPLAY");
  if (env != nullptr && *env != '\0') {
    const std::string display = env;
    if (!canConnect(display))
      throw IoError("cannot connect to the X display '" + display +
                    "' named by DISPLAY; start that X server, or unset DISPLAY to let rangenav start its own Xvfb");
    g_info = DisplayInfo{display, false, -1};
    g_ready = true;
    return g_info;
  }
  if (::access(options.xvfb_path.c_str(), X_OK) != 0)
    throw IoError("rendering needs an X server: DISPLAY is unset and Xvfb was not found at " + options.xvfb_path +
                  "; install it with `apt-get install xvfb` (or set DISPLAY)");
  const std::string display = startXvfb(options);
  // -displayfd reports once the server listens; check that a client really gets in.
  bool ok = false;
  for (int i = 0; i < 50 && !ok; ++i) {
    ok = canConnect(display);
    if (!ok) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (!ok) {
    g_xvfb.stop();
    throw IoError("Xvfb (" + options.xvfb_path + ") started on " + display + " but refuses connections");
  }
  ::setenv("DISPLAY", display.c_str(), 1);
  g_info = DisplayInfo{display, true, g_xvfb.pid};
  g_ready = true;
  return g_info;
}

void stopOwnDisplay() {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g_xvfb.pid > 0) {
    g_xvfb.stop();
    ::unsetenv("DISPLAY");
  }
  g_ready = false;
  g_info = DisplayInfo{};
}

}  // namespace rangenav::viz
