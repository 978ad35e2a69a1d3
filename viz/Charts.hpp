#pragma once
/// \file Charts.hpp
/// Headless charts for reports (VTK's vtkChartXY): line and scatter plots, histograms, and
/// maps of a value over the image grid with a colour bar. VTK-free header; every function calls
/// ensureDisplay(), renders offscreen and writes the PNG atomically. Serialized with the
/// renderers of Render.hpp (one VTK window at a time). White background.
#include <limits>
#include <string>
#include <vector>

namespace rangenav::viz {

struct Series {
  std::string name;
  std::vector<double> x, y;  ///< same length; non-finite pairs are left out
  bool points = false;       ///< true: scatter (markers); false: polyline
  /// true: x, y hold line segments, (x[2k], y[2k]) to (x[2k+1], y[2k+1]), each drawn on its own
  /// (one legend entry for all); points is ignored.
  bool segments = false;
  double marker_size = 7.0;  ///< scatter marker size [px]
};

struct ChartSpec {
  std::string title, x_label, y_label;
  int width = 900;   ///< [px]
  int height = 550;  ///< [px]
  std::vector<Series> series;  ///< drawn in paletteColour(1), paletteColour(2), ... order
  /// Fixed axis ranges (NaN: from the data).
  double x_min = std::numeric_limits<double>::quiet_NaN(), x_max = std::numeric_limits<double>::quiet_NaN();
  double y_min = std::numeric_limits<double>::quiet_NaN(), y_max = std::numeric_limits<double>::quiet_NaN();
  /// y values are image rows: the axis points down (row 0 at the top), as in an image.
  bool y_down = false;
};

/// Line / scatter chart; a legend (outside the plot area, right of it, so it hides no data)
/// when there is more than one series. InputError if a series has x and y of different lengths
/// (or an odd length for segments), or if no series has a finite point.
void plotChart(const ChartSpec& spec, const std::string& png_path);

/// Histogram of the finite values in `bins` equal bins over [min, max] (bars in paletteColour(1)).
/// InputError if bins < 1 or no value is finite.
void plotHistogram(const std::string& title, const std::string& x_label, const std::vector<double>& values, int bins,
                   const std::string& png_path, int width = 900, int height = 550);

/// A value per image pixel (rows x cols, row-major, row 0 at the top; NaN = no value, drawn
/// dark grey) as a colour map with a colour bar titled `colour_label`. Values of both signs get
/// a diverging map symmetric about 0, others a sequential one. InputError if values.size() !=
/// rows*cols or no value is finite.
void plotImageMap(const std::vector<double>& values, int rows, int cols, const std::string& title,
                  const std::string& colour_label, const std::string& png_path, int width = 900, int height = 700);

/// The same with a fixed colour range [lo, hi] (lo < hi; diverging when lo < 0 < hi), so that
/// maps drawn with the same range compare colour for colour. Values outside are clamped.
void plotImageMap(const std::vector<double>& values, int rows, int cols, double lo, double hi, const std::string& title,
                  const std::string& colour_label, const std::string& png_path, int width = 900, int height = 700);

}  // namespace rangenav::viz
