#pragma once
/// \file VtkDetail.hpp
/// Internal helpers shared by viz's .cpp files (includes VTK; never include from a public header).
#include <vtkLookupTable.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>

#include <mutex>
#include <string>

#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/lsan_interface.h>
#endif

#include "viz/Render.hpp"

namespace rangenav::viz::detail {

/// One VTK window at a time in this process.
std::mutex& renderMutex();

/// Under AddressSanitizer: LeakSanitizer ignores allocations made in this thread while it lives.
/// Mesa's GL driver (dlopen'ed by VTK, unloaded at exit) leaks a few small blocks per process
/// that LSan reports from an "<unknown module>", where no suppression file can name them.
/// Without ASan it does nothing.
struct ThirdPartyLeakScope {
  ThirdPartyLeakScope() {
#if defined(__SANITIZE_ADDRESS__)
    __lsan_disable();
#endif
  }
  ~ThirdPartyLeakScope() {
#if defined(__SANITIZE_ADDRESS__)
    __lsan_enable();
#endif
  }
  ThirdPartyLeakScope(const ThirdPartyLeakScope&) = delete;
  ThirdPartyLeakScope& operator=(const ThirdPartyLeakScope&) = delete;
};

/// Throws InputError unless 16 <= width, height <= 8192 (`what` names the caller).
void checkImageSize(int width, int height, const std::string& what);

/// Routes everything VTK prints to nowhere (once per process; makeOffscreenWindow calls it).
void silenceVtkOutput();
/// ensureDisplay(), then an offscreen window of the given size, no multisampling (pixel-exact
/// colours), with the warning display of VTK turned off (libraries do not print).
vtkSmartPointer<vtkRenderWindow> makeOffscreenWindow(int width, int height);

/// A renderer with the white background (kBackground), added to `window`, which it fills.
vtkSmartPointer<vtkRenderer> addRenderer(vtkRenderWindow* window);

/// Renders `window` and writes its colour buffer as an RGB PNG to png_path, atomically. Checks
/// that the captured image has the window's size. IoError if the PNG cannot be written.
void writeWindowPng(vtkRenderWindow* window, const std::string& png_path);

/// A title in black at the top centre.
void addTitle(vtkRenderer* renderer, const std::string& title, int height);

/// A black bar of a "nice" length (1, 2 or 5 x 10^k m, about a fifth of the image width) at the
/// bottom left, labelled with its length. metres_per_pixel > 0.
void addScaleBar(vtkRenderer* renderer, double metres_per_pixel, int width);

/// Grey level of NaN ("no value") in colour maps: dark grey, distinct from both maps.
constexpr int kNanGrey = 90;

/// 256-entry lookup table over [lo, hi]: viridis (sequential) or Moreland's cool-warm
/// blue -> light grey -> red (diverging). NaN maps to kNanGrey.
vtkSmartPointer<vtkLookupTable> makeLookupTable(double lo, double hi, bool diverging);

/// A scalar bar for `lut` on the right side, black labels, titled `title`.
void addColourBar(vtkRenderer* renderer, vtkLookupTable* lut, const std::string& title);
/// The same, at normalized viewport x with the given width (fractions of the window width).
void addColourBar(vtkRenderer* renderer, vtkLookupTable* lut, const std::string& title, double x, double width);

/// The "nice" scale-bar length [m] for a target length [m] (largest 1/2/5 x 10^k <= target).
double niceLength(double target_m);

inline void setColour(double out[3], const Rgb8& c) {
  for (int i = 0; i < 3; ++i) out[i] = c[i] / 255.0;
}

}  // namespace rangenav::viz::detail
