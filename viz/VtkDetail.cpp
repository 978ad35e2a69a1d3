/// \file VtkDetail.cpp
#include "viz/VtkDetail.hpp"

#include <vtkObjectFactory.h>
#include <vtkOutputWindow.h>

#include <mutex>

#include <vtkActor2D.h>
#include <vtkCellArray.h>
#include <vtkColorTransferFunction.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper2D.h>
#include <vtkProperty2D.h>
#include <vtkScalarBarActor.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkWindowToImageFilter.h>

#include <cmath>
#include <cstdio>

#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "viz/Display.hpp"

namespace rangenav::viz::detail {

std::mutex& renderMutex() {
  static std::mutex m;
  return m;
}

void checkImageSize(int width, int height, const std::string& what) {
  if (width < 16 || height < 16 || width > 8192 || height > 8192)
    throw InputError(what + ": image size " + std::to_string(width) + "x" + std::to_string(height) +
                     " px, expected width and height in [16, 8192]");
}

namespace {
/// Swallows everything VTK would print (warnings, errors, debug text): a library never prints,
/// and a VTK failure that matters shows up as a missing or wrong image, which we check.
class SilentOutputWindow : public vtkOutputWindow {
public:
  static SilentOutputWindow* New();
  vtkTypeMacro(SilentOutputWindow, vtkOutputWindow);
  void DisplayText(const char*) override {}
};
vtkStandardNewMacro(SilentOutputWindow);
}  // namespace

void silenceVtkOutput() {
  static std::once_flag once;
  std::call_once(once, [] {
    vtkObject::GlobalWarningDisplayOff();
    vtkNew<SilentOutputWindow> quiet;
    vtkOutputWindow::SetInstance(quiet);
  });
}

vtkSmartPointer<vtkRenderWindow> makeOffscreenWindow(int width, int height) {
  silenceVtkOutput();
  ensureDisplay();
  auto window = vtkSmartPointer<vtkRenderWindow>::New();
  window->SetOffScreenRendering(1);
  window->SetMultiSamples(0);
  window->SetSize(width, height);
  return window;
}

vtkSmartPointer<vtkRenderer> addRenderer(vtkRenderWindow* window) {
  auto renderer = vtkSmartPointer<vtkRenderer>::New();
  double bg[3];
  setColour(bg, kBackground);
  renderer->SetBackground(bg);
  window->AddRenderer(renderer);
  return renderer;
}

void writeWindowPng(vtkRenderWindow* window, const std::string& png_path) {
  window->Render();
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->Update();
  vtkImageData* image = grab->GetOutput();
  int dims[3] = {0, 0, 0};
  image->GetDimensions(dims);
  const int* size = window->GetSize();
  if (dims[0] != size[0] || dims[1] != size[1])
    throw IoError(png_path + ": captured a " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) +
                  " image from a " + std::to_string(size[0]) + "x" + std::to_string(size[1]) +
                  " render window (is the X server working?)");
  writeAtomically(png_path, [&](const std::string& tmp) {
    vtkNew<vtkPNGWriter> writer;
    writer->SetInputData(image);
    writer->SetFileName(tmp.c_str());
    writer->Write();
    if (writer->GetErrorCode() != 0)
      throw IoError(png_path + ": cannot write the PNG (VTK error code " + std::to_string(writer->GetErrorCode()) + ")");
  });
}

void addTitle(vtkRenderer* renderer, const std::string& title, int height) {
  if (title.empty()) return;
  vtkNew<vtkTextActor> text;
  text->SetInput(title.c_str());
  vtkTextProperty* p = text->GetTextProperty();
  p->SetFontSize(std::max(12, height / 32));
  p->SetColor(0, 0, 0);
  p->SetJustificationToCentered();
  p->SetVerticalJustificationToTop();
  text->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
  text->SetPosition(0.5, 0.98);
  renderer->AddActor2D(text);
}

double niceLength(double target_m) {
  const double decade = std::pow(10.0, std::floor(std::log10(target_m)));
  for (double m : {5.0, 2.0, 1.0})
    if (m * decade <= target_m * (1 + 1e-9)) return m * decade;
  return decade;
}

void addScaleBar(vtkRenderer* renderer, double metres_per_pixel, int width) {
  if (!(metres_per_pixel > 0) || !std::isfinite(metres_per_pixel)) return;
  const double length_m = niceLength(0.2 * width * metres_per_pixel);
  const double length_px = length_m / metres_per_pixel;
  const double x0 = 20, y0 = 20, tick = 6;
  vtkNew<vtkPoints> pts;
  pts->InsertNextPoint(x0, y0, 0);
  pts->InsertNextPoint(x0 + length_px, y0, 0);
  pts->InsertNextPoint(x0, y0 - tick, 0);
  pts->InsertNextPoint(x0, y0 + tick, 0);
  pts->InsertNextPoint(x0 + length_px, y0 - tick, 0);
  pts->InsertNextPoint(x0 + length_px, y0 + tick, 0);
  vtkNew<vtkCellArray> lines;
  for (vtkIdType a : {0, 2, 4}) {
    const vtkIdType ids[2] = {a, a + 1};
    lines->InsertNextCell(2, ids);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(pts);
  poly->SetLines(lines);
  vtkNew<vtkPolyDataMapper2D> mapper;
  mapper->SetInputData(poly);
  vtkNew<vtkActor2D> bar;
  bar->SetMapper(mapper);
  bar->GetProperty()->SetColor(0, 0, 0);
  bar->GetProperty()->SetLineWidth(3);
  renderer->AddActor2D(bar);

  char label[64];
  if (length_m >= 1) std::snprintf(label, sizeof label, "%g m", length_m);
  else if (length_m >= 0.01) std::snprintf(label, sizeof label, "%g cm", length_m * 100);
  else std::snprintf(label, sizeof label, "%g mm", length_m * 1000);
  vtkNew<vtkTextActor> text;
  text->SetInput(label);
  text->GetTextProperty()->SetFontSize(16);
  text->GetTextProperty()->SetColor(0, 0, 0);
  text->GetTextProperty()->SetJustificationToCentered();
  text->SetDisplayPosition(static_cast<int>(x0 + length_px / 2), static_cast<int>(y0 + tick + 4));
  renderer->AddActor2D(text);
}

vtkSmartPointer<vtkLookupTable> makeLookupTable(double lo, double hi, bool diverging) {
  if (!(hi > lo)) {  // a constant value: widen the range so the table stays valid
    const double pad = std::max(1e-6, std::abs(lo) * 1e-3);
    lo -= pad;
    hi += pad;
  }
  vtkNew<vtkColorTransferFunction> ctf;
  if (diverging) {  // Moreland's cool-warm map
    ctf->SetColorSpaceToDiverging();
    ctf->AddRGBPoint(0.0, 0.230, 0.299, 0.754);
    ctf->AddRGBPoint(0.5, 0.865, 0.865, 0.865);
    ctf->AddRGBPoint(1.0, 0.706, 0.016, 0.150);
  } else {  // viridis (perceptually uniform, dark purple -> blue -> green -> yellow), 11 stops
    const double stops[11][3] = {{0.267, 0.005, 0.329}, {0.283, 0.141, 0.458}, {0.254, 0.265, 0.530},
                                 {0.207, 0.372, 0.553}, {0.164, 0.471, 0.558}, {0.128, 0.567, 0.551},
                                 {0.135, 0.659, 0.518}, {0.267, 0.749, 0.441}, {0.478, 0.821, 0.318},
                                 {0.741, 0.873, 0.150}, {0.993, 0.906, 0.144}};
    ctf->SetColorSpaceToRGB();
    for (int i = 0; i < 11; ++i) ctf->AddRGBPoint(i / 10.0, stops[i][0], stops[i][1], stops[i][2]);
  }
  auto lut = vtkSmartPointer<vtkLookupTable>::New();
  lut->SetNumberOfTableValues(256);
  for (int i = 0; i < 256; ++i) {
    double c[3];
    ctf->GetColor(i / 255.0, c);
    lut->SetTableValue(i, c[0], c[1], c[2], 1.0);
  }
  lut->SetTableRange(lo, hi);
  lut->SetNanColor(kNanGrey / 255.0, kNanGrey / 255.0, kNanGrey / 255.0, 1.0);
  return lut;
}

void addColourBar(vtkRenderer* renderer, vtkLookupTable* lut, const std::string& title) {
  addColourBar(renderer, lut, title, 0.88, 0.10);
}

void addColourBar(vtkRenderer* renderer, vtkLookupTable* lut, const std::string& title, double x, double width) {
  vtkNew<vtkScalarBarActor> bar;
  bar->SetLookupTable(lut);
  bar->SetTitle(title.c_str());
  bar->SetNumberOfLabels(5);
  bar->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
  bar->GetPositionCoordinate()->SetValue(x, 0.12);
  bar->SetWidth(width);
  bar->SetHeight(0.75);
  bar->UnconstrainedFontSizeOn();
  bar->SetVerticalTitleSeparation(8);
  for (vtkTextProperty* p : {bar->GetTitleTextProperty(), bar->GetLabelTextProperty()}) {
    p->SetColor(0, 0, 0);
    p->SetFontSize(14);
    p->BoldOff();
    p->ItalicOff();
    p->ShadowOff();
  }
  renderer->AddActor2D(bar);
}

}  // namespace rangenav::viz::detail
