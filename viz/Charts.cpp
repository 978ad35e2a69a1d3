/// \file Charts.cpp
/// Report charts with VTK's charts module (vtkChartXY in a vtkContextView), rendered offscreen.
#include "viz/Charts.hpp"

#include <vtkActor.h>
#include <vtkAxis.h>
#include <vtkCamera.h>
#include <vtkCellData.h>
#include <vtkChartLegend.h>
#include <vtkChartXY.h>
#include <vtkContextScene.h>
#include <vtkContextView.h>
#include <vtkDataSetMapper.h>
#include <vtkDoubleArray.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPen.h>
#include <vtkPlot.h>
#include <vtkPlotPoints.h>
#include <vtkProperty.h>
#include <vtkTable.h>
#include <vtkTextProperty.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/Error.hpp"
#include "viz/Render.hpp"
#include "viz/VtkDetail.hpp"

namespace rangenav::viz {
namespace {

void styleAxis(vtkAxis* axis, const std::string& title) {
  axis->SetTitle(title);
  axis->GetTitleProperties()->SetFontSize(16);
  axis->GetLabelProperties()->SetFontSize(14);
}

/// A white chart in an offscreen context view of the given size.
struct ChartWindow {
  vtkSmartPointer<vtkRenderWindow> window;
  vtkNew<vtkContextView> view;
  vtkNew<vtkChartXY> chart;

  // The window first (member order): it silences VTK's output before vtkContextView's
  // constructor can warn about its interactor style.
  ChartWindow(int width, int height, const std::string& title, const std::string& x_label,
              const std::string& y_label)
      : window(detail::makeOffscreenWindow(width, height)) {
    view->SetRenderWindow(window);
    view->GetRenderer()->SetBackground(1, 1, 1);
    view->GetScene()->AddItem(chart);
    chart->SetTitle(title);
    chart->GetTitleProperties()->SetFontSize(18);
    chart->GetTitleProperties()->SetColor(0, 0, 0);
    styleAxis(chart->GetAxis(vtkAxis::BOTTOM), x_label);
    styleAxis(chart->GetAxis(vtkAxis::LEFT), y_label);
  }
};

vtkSmartPointer<vtkTable> xyTable(const std::vector<double>& x, const std::vector<double>& y, const std::string& name) {
  vtkNew<vtkDoubleArray> xs, ys;
  xs->SetName("x");
  ys->SetName(name.empty() ? "y" : name.c_str());
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) continue;
    xs->InsertNextValue(x[i]);
    ys->InsertNextValue(y[i]);
  }
  auto table = vtkSmartPointer<vtkTable>::New();
  table->AddColumn(xs);
  table->AddColumn(ys);
  return table;
}

void colourPlot(vtkPlot* plot, std::uint32_t index) {
  const Rgb8 c = paletteColour(index);
  plot->SetColor(c[0], c[1], c[2], 255);
}

}  // namespace

void plotChart(const ChartSpec& spec, const std::string& png_path) {
  const std::string what = "chart " + png_path;
  detail::checkImageSize(spec.width, spec.height, what);
  bool any = false;
  for (const Series& s : spec.series) {
    if (s.x.size() != s.y.size())
      throw InputError(what + ": series '" + s.name + "' has " + std::to_string(s.x.size()) + " x values and " +
                       std::to_string(s.y.size()) + " y values");
    for (std::size_t i = 0; i < s.x.size() && !any; ++i) any = std::isfinite(s.x[i]) && std::isfinite(s.y[i]);
  }
  if (!any) throw InputError(what + ": no series has a finite point to draw");

  std::lock_guard<std::mutex> lock(detail::renderMutex());
  const detail::ThirdPartyLeakScope mesa_leaks;
  ChartWindow cw(spec.width, spec.height, spec.title, spec.x_label, spec.y_label);
  std::vector<vtkSmartPointer<vtkTable>> tables;  // alive until rendered
  for (std::size_t k = 0; k < spec.series.size(); ++k) {
    const Series& s = spec.series[k];
    tables.push_back(xyTable(s.x, s.y, s.name));
    if (tables.back()->GetNumberOfRows() == 0) continue;
    vtkPlot* plot = cw.chart->AddPlot(s.points ? vtkChart::POINTS : vtkChart::LINE);
    plot->SetInputData(tables.back(), 0, 1);
    colourPlot(plot, static_cast<std::uint32_t>(k + 1));
    plot->SetWidth(2.0);
    if (auto* points = vtkPlotPoints::SafeDownCast(plot); points && s.points) {
      points->SetMarkerStyle(vtkPlotPoints::CIRCLE);
      points->SetMarkerSize(7);
    }
  }
  cw.chart->SetShowLegend(spec.series.size() > 1);
  detail::writeWindowPng(cw.window, png_path);
}

void plotHistogram(const std::string& title, const std::string& x_label, const std::vector<double>& values, int bins,
                   const std::string& png_path, int width, int height) {
  const std::string what = "histogram " + png_path;
  detail::checkImageSize(width, height, what);
  if (bins < 1 || bins > 10000) throw InputError(what + ": " + std::to_string(bins) + " bins, expected 1 to 10000");
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : values)
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  if (!std::isfinite(lo)) throw InputError(what + ": no finite value to count");
  if (!(hi > lo)) {  // one distinct value: a bin of unit width around it
    lo -= 0.5;
    hi += 0.5;
  }
  const double step = (hi - lo) / bins;
  std::vector<double> centre(static_cast<std::size_t>(bins)), count(static_cast<std::size_t>(bins), 0.0);
  for (int b = 0; b < bins; ++b) centre[static_cast<std::size_t>(b)] = lo + (b + 0.5) * step;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    const int b = std::min(bins - 1, static_cast<int>((v - lo) / step));
    count[static_cast<std::size_t>(b)] += 1;
  }

  std::lock_guard<std::mutex> lock(detail::renderMutex());
  const detail::ThirdPartyLeakScope mesa_leaks;
  ChartWindow cw(width, height, title, x_label, "count");
  auto table = xyTable(centre, count, "count");
  vtkPlot* bars = cw.chart->AddPlot(vtkChart::BAR);
  bars->SetInputData(table, 0, 1);
  colourPlot(bars, 1);
  cw.chart->SetBarWidthFraction(0.9f);
  detail::writeWindowPng(cw.window, png_path);
}

void plotImageMap(const std::vector<double>& values, int rows, int cols, const std::string& title,
                  const std::string& colour_label, const std::string& png_path, int width, int height) {
  const std::string what = "image map " + png_path;
  detail::checkImageSize(width, height, what);
  if (rows <= 0 || cols <= 0 || values.size() != static_cast<std::size_t>(rows) * cols)
    throw InputError(what + ": " + std::to_string(values.size()) + " values for " + std::to_string(rows) + " x " +
                     std::to_string(cols) + " pixels");
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : values)
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  if (!std::isfinite(lo)) throw InputError(what + ": no finite value to draw");
  const bool diverging = lo < 0 && hi > 0;
  if (diverging) {
    const double m = std::max(-lo, hi);
    lo = -m;
    hi = m;
  }

  std::lock_guard<std::mutex> lock(detail::renderMutex());
  const detail::ThirdPartyLeakScope mesa_leaks;
  auto window = detail::makeOffscreenWindow(width, height);
  const auto renderer = detail::addRenderer(window);
  // One cell per pixel; image row 0 at the top (cell row rows-1 of the image data).
  vtkNew<vtkImageData> image;
  image->SetDimensions(cols + 1, rows + 1, 1);
  vtkNew<vtkDoubleArray> cells;
  cells->SetNumberOfTuples(static_cast<vtkIdType>(rows) * cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      cells->SetValue(static_cast<vtkIdType>(rows - 1 - r) * cols + c,
                      values[static_cast<std::size_t>(r) * cols + c]);
  image->GetCellData()->SetScalars(cells);
  auto lut = detail::makeLookupTable(lo, hi, diverging);
  vtkNew<vtkDataSetMapper> mapper;
  mapper->SetInputData(image);
  mapper->SetScalarModeToUseCellData();
  mapper->SetLookupTable(lut);
  mapper->UseLookupTableScalarRangeOn();
  mapper->SetColorModeToMapScalars();
  vtkNew<vtkActor> actor;
  actor->SetMapper(mapper);
  actor->GetProperty()->LightingOff();
  renderer->AddActor(actor);
  // Leave the right 20 % of the window to the colour bar.
  renderer->SetViewport(0, 0, 1, 1);
  vtkCamera* cam = renderer->GetActiveCamera();
  cam->ParallelProjectionOn();
  const double usable_w = 0.8 * width, usable_h = 0.88 * height;
  const double half_h = std::max(rows / 2.0, cols * height / (2.0 * usable_w)) * height / usable_h;
  // Centre the image in the left 80 %: shift the camera right by 10 % of the window width.
  const double world_per_px = 2 * half_h / height;
  const double cx = cols / 2.0 + 0.1 * width * world_per_px, cy = rows / 2.0;
  cam->SetPosition(cx, cy, 10);
  cam->SetFocalPoint(cx, cy, 0);
  cam->SetViewUp(0, 1, 0);
  cam->SetParallelScale(half_h);
  cam->SetClippingRange(1, 20);
  detail::addColourBar(renderer, lut, colour_label);
  detail::addTitle(renderer, title, height);
  detail::writeWindowPng(window, png_path);
}

}  // namespace rangenav::viz
