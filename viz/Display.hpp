#pragma once
/// \file Display.hpp
/// An X display for VTK's offscreen rendering. VTK here is built for X11/GLX only (no EGL, no
/// OSMesa), so even offscreen rendering needs an X server. ensureDisplay() makes sure one is
/// reachable before any VTK window is created:
/// - DISPLAY set: checks that the server accepts a connection (else IoError, one line);
/// - DISPLAY unset: starts a private Xvfb (display number chosen by Xvfb itself through
///   -displayfd, so concurrent processes never collide), waits until it accepts connections,
///   sets DISPLAY for this process and kills the server at process exit;
/// - DISPLAY unset and no Xvfb: IoError saying what to install (`apt-get install xvfb`).
/// Thread-safe; the first successful call does the work, later calls return at once.
#include <string>

namespace rangenav::viz {

struct DisplayOptions {
  std::string xvfb_path = "/usr/bin/Xvfb";  ///< Xvfb executable used when DISPLAY is unset
  double start_timeout_s = 30.0;            ///< [s] wait for Xvfb to accept connections
};

struct DisplayInfo {
  std::string display;      ///< value of DISPLAY in use (":42")
  bool started_xvfb = false;  ///< true if this process started its own Xvfb
  int xvfb_pid = -1;          ///< pid of that Xvfb (-1 if none)
};

/// Makes sure DISPLAY names a reachable X server (see the file comment). Throws IoError.
DisplayInfo ensureDisplay(const DisplayOptions& options = {});

/// Stops the Xvfb that ensureDisplay() started, if any, and unsets DISPLAY again (it also
/// happens at exit). For tests; no VTK window may be alive when this is called.
void stopOwnDisplay();

}  // namespace rangenav::viz
