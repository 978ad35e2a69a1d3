/// \file Render.cpp
/// Cloud, occupancy-grid and safe-map snapshots with VTK, offscreen.
#include "viz/Render.hpp"

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDataSetMapper.h>
#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkActor2D.h>
#include <vtkPolyDataMapper2D.h>
#include <vtkProperty2D.h>
#include <vtkTextActor.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <functional>
#include <cmath>
#include <limits>

#include "core/Error.hpp"
#include "viz/VtkDetail.hpp"

namespace rangenav::viz {
namespace {

constexpr Rgb8 kPalette[12] = {{68, 119, 170}, {238, 102, 119}, {34, 136, 51},  {204, 187, 68},
                               {102, 204, 238}, {170, 51, 119},  {51, 34, 136},  {68, 170, 153},
                               {153, 153, 51},  {136, 34, 85},   {238, 119, 51}, {204, 51, 17}};


/// Orthonormal camera frame of a view: forward (into the scene), up, and right = forward x up.
struct ViewFrame {
  Eigen::Vector3d forward, up, right;
};

ViewFrame frameOf(View v) {
  ViewFrame f;
  switch (v) {
    case View::Front:
    case View::Sensor:
      f.forward = Eigen::Vector3d::UnitZ();
      f.up = Eigen::Vector3d::UnitY();
      break;
    case View::Top:
      f.forward = -Eigen::Vector3d::UnitY();
      f.up = Eigen::Vector3d::UnitZ();
      break;
    case View::Iso: {
      f.forward = Eigen::Vector3d(-1, -1, 1).normalized();  // from behind (-z), above (+y), the +x side
      const Eigen::Vector3d y = Eigen::Vector3d::UnitY();
      f.up = (y - y.dot(f.forward) * f.forward).normalized();
      break;
    }
  }
  f.right = f.forward.cross(f.up);
  return f;
}

/// Parallel camera looking along frame.forward that fits the given points' extents (in the
/// frame's right/up coordinates) with kViewFitFactor. Returns metres per pixel.
double fitParallelCamera(vtkRenderer* renderer, const ViewFrame& f, const std::vector<Eigen::Vector3d>& pts,
                         int width, int height) {
  double lo[3] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                  std::numeric_limits<double>::infinity()};
  double hi[3] = {-lo[0], -lo[1], -lo[2]};
  for (const auto& p : pts) {
    const double c[3] = {p.dot(f.right), p.dot(f.up), p.dot(f.forward)};
    for (int i = 0; i < 3; ++i) {
      lo[i] = std::min(lo[i], c[i]);
      hi[i] = std::max(hi[i], c[i]);
    }
  }
  const double aspect = static_cast<double>(width) / height;
  double half_height = std::max((hi[1] - lo[1]) / 2, (hi[0] - lo[0]) / (2 * aspect)) * kViewFitFactor;
  if (!(half_height > 0)) half_height = 0.5;  // a single point: show a metre
  const double depth = std::max(hi[2] - lo[2], 1.0);
  const Eigen::Vector3d centre =
      f.right * (lo[0] + hi[0]) / 2 + f.up * (lo[1] + hi[1]) / 2 + f.forward * (lo[2] + hi[2]) / 2;
  const Eigen::Vector3d eye = centre - f.forward * (depth + 1.0);
  vtkCamera* cam = renderer->GetActiveCamera();
  cam->ParallelProjectionOn();
  cam->SetPosition(eye.x(), eye.y(), eye.z());
  cam->SetFocalPoint(centre.x(), centre.y(), centre.z());
  cam->SetViewUp(f.up.x(), f.up.y(), f.up.z());
  cam->SetParallelScale(half_height);
  cam->SetClippingRange(0.5, 2 * depth + 2.5);
  return 2 * half_height / height;
}

std::string colourTitle(ColorBy c) {
  switch (c) {
    case ColorBy::Height: return "height y [m]";
    case ColorBy::Intensity: return "intensity";
    case ColorBy::Residual: return "residual [m]";
    default: return "";
  }
}

/// Renderer with the white background, for map images: parallel camera over the rectangle
/// [x0, x1] x [y0, y1] (world x right, y up), fitted with kViewFitFactor. Returns m per px.
double fitMapCamera(vtkRenderer* renderer, double x0, double y0, double x1, double y1, int width, int height) {
  ViewFrame f{-Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::Zero()};
  f.right = f.forward.cross(f.up);  // = +x
  const std::vector<Eigen::Vector3d> corners = {{x0, y0, 0}, {x1, y1, 0}};
  return fitParallelCamera(renderer, f, corners, width, height);
}

void checkGrid(const Grid2D& g, std::size_t cells, const std::string& what) {
  if (g.width <= 0 || g.height <= 0 || !(g.resolution_m > 0))
    throw InputError(what + ": grid is " + std::to_string(g.width) + "x" + std::to_string(g.height) +
                     " cells of " + std::to_string(g.resolution_m) + " m, expected positive sizes");
  if (cells != static_cast<std::size_t>(g.width) * g.height)
    throw InputError(what + ": " + std::to_string(cells) + " cell values for a " + std::to_string(g.width) + "x" +
                     std::to_string(g.height) + " grid");
}

/// Adds the cells (one colour each, from colourOf(i)) as a flat image at z = 0.
template <class ColourOf>
void addCells(vtkRenderer* renderer, const Grid2D& g, ColourOf colourOf) {
  vtkNew<vtkImageData> image;
  image->SetDimensions(g.width + 1, g.height + 1, 1);
  image->SetSpacing(g.resolution_m, g.resolution_m, 1);
  image->SetOrigin(g.origin_m.x(), g.origin_m.y(), 0);
  vtkNew<vtkUnsignedCharArray> colours;
  colours->SetNumberOfComponents(3);
  colours->SetNumberOfTuples(static_cast<vtkIdType>(g.width) * g.height);
  unsigned char* out = colours->GetPointer(0);
  for (std::size_t i = 0; i < static_cast<std::size_t>(g.width) * g.height; ++i) {
    const Rgb8 c = colourOf(i);
    out[3 * i] = c[0];
    out[3 * i + 1] = c[1];
    out[3 * i + 2] = c[2];
  }
  image->GetCellData()->SetScalars(colours);
  vtkNew<vtkDataSetMapper> mapper;
  mapper->SetInputData(image);
  mapper->SetScalarModeToUseCellData();
  mapper->SetColorModeToDirectScalars();
  vtkNew<vtkActor> actor;
  actor->SetMapper(mapper);
  actor->GetProperty()->LightingOff();
  renderer->AddActor(actor);
}

void addPath(vtkRenderer* renderer, const std::vector<std::array<double, 2>>& path_m, float width_px) {
  if (path_m.empty()) return;
  vtkNew<vtkPoints> pts;
  for (const auto& p : path_m) pts->InsertNextPoint(p[0], p[1], 0.01);
  vtkNew<vtkCellArray> line;
  line->InsertNextCell(static_cast<vtkIdType>(path_m.size()));
  for (vtkIdType i = 0; i < static_cast<vtkIdType>(path_m.size()); ++i) line->InsertCellPoint(i);
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(pts);
  poly->SetLines(line);
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputData(poly);
  mapper->ScalarVisibilityOff();
  vtkNew<vtkActor> actor;
  actor->SetMapper(mapper);
  double c[3];
  detail::setColour(c, kPathColour);
  actor->GetProperty()->SetColor(c);
  actor->GetProperty()->SetLineWidth(width_px);
  actor->GetProperty()->LightingOff();
  renderer->AddActor(actor);
  // Start (green) and goal (red) markers.
  const std::array<std::pair<std::array<double, 2>, Rgb8>, 2> ends = {
      std::make_pair(path_m.front(), Rgb8{0, 170, 0}), std::make_pair(path_m.back(), Rgb8{220, 0, 0})};
  for (const auto& [p, colour] : ends) {
    vtkNew<vtkPoints> one;
    one->InsertNextPoint(p[0], p[1], 0.02);
    vtkNew<vtkCellArray> vert;
    const vtkIdType id = 0;
    vert->InsertNextCell(1, &id);
    vtkNew<vtkPolyData> dot;
    dot->SetPoints(one);
    dot->SetVerts(vert);
    vtkNew<vtkPolyDataMapper> m;
    m->SetInputData(dot);
    vtkNew<vtkActor> a;
    a->SetMapper(m);
    detail::setColour(c, colour);
    a->GetProperty()->SetColor(c);
    a->GetProperty()->SetPointSize(3 * width_px + 4);
    a->GetProperty()->LightingOff();
    renderer->AddActor(a);
  }
}

void checkPath(const std::vector<std::array<double, 2>>& path_m, const std::string& what) {
  for (std::size_t i = 0; i < path_m.size(); ++i)
    if (!std::isfinite(path_m[i][0]) || !std::isfinite(path_m[i][1]))
      throw InputError(what + ": path point " + std::to_string(i) + " is not finite");
}

/// Legend of the four safe-map levels in the top-right corner: a white box with a coloured
/// square and a black name per level.
void addSafeLegend(vtkRenderer* renderer, int width, int height) {
  const char* names[4] = {"collision", "physical safe", "vision safe", "unknown"};
  const int font = std::max(11, std::min(16, height / 40));
  const int line = font + 6, box_w = 9 * font + 10, box_h = 4 * line + 10;
  const int x0 = width - box_w - 10, y0 = height - box_h - 10 - (height / 32 + 8);  // below the title
  auto rect = [&](int ax, int ay, int bx, int by, const Rgb8& fill, bool outline) {
    vtkNew<vtkPoints> pts;
    pts->InsertNextPoint(ax, ay, 0);
    pts->InsertNextPoint(bx, ay, 0);
    pts->InsertNextPoint(bx, by, 0);
    pts->InsertNextPoint(ax, by, 0);
    vtkNew<vtkCellArray> cells;
    const vtkIdType quad[4] = {0, 1, 2, 3};
    if (outline) {
      const vtkIdType loop[5] = {0, 1, 2, 3, 0};
      cells->InsertNextCell(5, loop);
    } else {
      cells->InsertNextCell(4, quad);
    }
    vtkNew<vtkPolyData> poly;
    poly->SetPoints(pts);
    if (outline) poly->SetLines(cells);
    else poly->SetPolys(cells);
    vtkNew<vtkPolyDataMapper2D> mapper;
    mapper->SetInputData(poly);
    vtkNew<vtkActor2D> actor;
    actor->SetMapper(mapper);
    double c[3];
    detail::setColour(c, fill);
    actor->GetProperty()->SetColor(c);
    renderer->AddActor2D(actor);
  };
  rect(x0, y0, x0 + box_w, y0 + box_h, kBackground, false);
  rect(x0, y0, x0 + box_w, y0 + box_h, Rgb8{0, 0, 0}, true);
  for (int i = 0; i < 4; ++i) {
    const int y = y0 + box_h - 5 - (i + 1) * line;
    rect(x0 + 6, y + 3, x0 + 6 + font, y + 3 + font, safeLevelColour(static_cast<ConfigClass>(i)), false);
    vtkNew<vtkTextActor> text;
    text->SetInput(names[i]);
    text->GetTextProperty()->SetFontSize(font);
    text->GetTextProperty()->SetColor(0, 0, 0);
    text->SetDisplayPosition(x0 + 12 + font, y + 3);
    renderer->AddActor2D(text);
  }
}

void renderMap(const Grid2D& g, const std::vector<std::array<double, 2>>& path_m, const MapRenderOptions& o,
               const std::string& png_path, const std::function<Rgb8(std::size_t)>& colourOf, bool legend) {
  std::lock_guard<std::mutex> lock(detail::renderMutex());
  const detail::ThirdPartyLeakScope mesa_leaks;
  auto window = detail::makeOffscreenWindow(o.width, o.height);
  const auto renderer = detail::addRenderer(window);
  addCells(renderer, g, colourOf);
  addPath(renderer, path_m, o.path_width);
  const double x1 = g.origin_m.x() + g.width * g.resolution_m, y1 = g.origin_m.y() + g.height * g.resolution_m;
  const double mpp = fitMapCamera(renderer, g.origin_m.x(), g.origin_m.y(), x1, y1, o.width, o.height);
  if (o.scale_bar) detail::addScaleBar(renderer, mpp, o.width);
  detail::addTitle(renderer, o.title, o.height);
  if (legend) addSafeLegend(renderer, o.width, o.height);
  detail::writeWindowPng(window, png_path);
}

}  // namespace

Rgb8 paletteColour(std::uint32_t label) {
  if (label == 0) return kNoLabel;
  return kPalette[(label - 1) % 12];
}

ColorBy colorByFromString(const std::string& s, const std::string& where) {
  if (s == "height") return ColorBy::Height;
  if (s == "intensity") return ColorBy::Intensity;
  if (s == "label") return ColorBy::Label;
  if (s == "residual") return ColorBy::Residual;
  if (s == "rgb") return ColorBy::Rgb;
  throw InputError(where + ": unknown colouring '" + s + "', expected height, intensity, label, residual or rgb");
}

View viewFromString(const std::string& s, const std::string& where) {
  if (s == "front") return View::Front;
  if (s == "top") return View::Top;
  if (s == "iso") return View::Iso;
  if (s == "sensor") return View::Sensor;
  throw InputError(where + ": unknown view '" + s + "', expected front, top, iso or sensor");
}

void renderCloud(const OrganizedCloud& cloud, const RenderOptions& o, const std::string& png_path,
                 const std::vector<std::uint32_t>* labels, const std::vector<float>* residual_m,
                 const std::vector<Rgb8>* rgb) {
  const std::string what = "render " + png_path;
  detail::checkImageSize(o.width, o.height, what);
  if (!(o.point_size > 0) || o.point_size > 64) throw InputError(what + ": point size must be in (0, 64] px");
  if (o.view == View::Sensor && !(o.sensor_v_fov_rad > 0 && o.sensor_v_fov_rad < 3.1))
    throw InputError(what + ": sensor view angle must be in (0, 3.1) rad");
  auto checkSize = [&](std::size_t n, const char* name, bool needed) {
    if (needed && n != cloud.size())
      throw InputError(what + ": " + std::to_string(n) + " " + name + " for a cloud of " + std::to_string(cloud.size()) +
                       " points");
  };
  if (o.color == ColorBy::Label && labels == nullptr) throw InputError(what + ": colouring by label needs labels");
  if (o.color == ColorBy::Residual && residual_m == nullptr)
    throw InputError(what + ": colouring by residual needs residuals");
  if (o.color == ColorBy::Rgb && rgb == nullptr) throw InputError(what + ": colouring by rgb needs colours");
  if (o.color == ColorBy::Label) checkSize(labels->size(), "labels", true);
  if (o.color == ColorBy::Residual) checkSize(residual_m->size(), "residuals", true);
  if (o.color == ColorBy::Rgb) checkSize(rgb->size(), "colours", true);

  // The points to draw (finite, and with a finite residual when colouring by residual).
  std::vector<std::size_t> keep;
  keep.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (isFinite(cloud.points[i]) && (o.color != ColorBy::Residual || std::isfinite((*residual_m)[i]))) keep.push_back(i);
  if (keep.empty()) throw InputError(what + ": the cloud has no finite point to draw");

  vtkNew<vtkPoints> pts;
  pts->SetDataTypeToFloat();
  pts->SetNumberOfPoints(static_cast<vtkIdType>(keep.size()));
  vtkNew<vtkCellArray> verts;
  std::vector<Eigen::Vector3d> fit_pts;
  fit_pts.reserve(keep.size());
  for (std::size_t k = 0; k < keep.size(); ++k) {
    const CloudPoint& p = cloud.points[keep[k]];
    pts->SetPoint(static_cast<vtkIdType>(k), p.x, p.y, p.z);
    const vtkIdType id = static_cast<vtkIdType>(k);
    verts->InsertNextCell(1, &id);
    fit_pts.emplace_back(p.x, p.y, p.z);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(pts);
  poly->SetVerts(verts);

  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputData(poly);
  mapper->SetScalarModeToUsePointData();
  vtkSmartPointer<vtkLookupTable> lut;
  if (o.color == ColorBy::Label || o.color == ColorBy::Rgb) {
    vtkNew<vtkUnsignedCharArray> colours;
    colours->SetNumberOfComponents(3);
    colours->SetNumberOfTuples(static_cast<vtkIdType>(keep.size()));
    for (std::size_t k = 0; k < keep.size(); ++k) {
      const Rgb8 c = o.color == ColorBy::Label ? paletteColour((*labels)[keep[k]]) : (*rgb)[keep[k]];
      colours->SetTypedTuple(static_cast<vtkIdType>(k), c.data());
    }
    poly->GetPointData()->SetScalars(colours);
    mapper->SetColorModeToDirectScalars();
  } else {
    vtkNew<vtkFloatArray> values;
    values->SetNumberOfTuples(static_cast<vtkIdType>(keep.size()));
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t k = 0; k < keep.size(); ++k) {
      const std::size_t i = keep[k];
      const float v = o.color == ColorBy::Height      ? cloud.points[i].y
                      : o.color == ColorBy::Intensity ? cloud.points[i].intensity
                                                      : (*residual_m)[i];
      values->SetValue(static_cast<vtkIdType>(k), v);
      if (std::isfinite(v)) {
        lo = std::min<double>(lo, v);
        hi = std::max<double>(hi, v);
      }
    }
    const bool diverging = o.color == ColorBy::Residual;
    if (!std::isfinite(lo)) lo = hi = 0;  // intensity absent everywhere: every point NaN grey
    if (diverging) {
      const double m = std::max(std::abs(lo), std::abs(hi));
      lo = -m;
      hi = m;
    }
    lut = detail::makeLookupTable(lo, hi, diverging);
    poly->GetPointData()->SetScalars(values);
    mapper->SetLookupTable(lut);
    mapper->UseLookupTableScalarRangeOn();
    mapper->SetColorModeToMapScalars();
  }
  mapper->ScalarVisibilityOn();

  std::lock_guard<std::mutex> lock(detail::renderMutex());
  const detail::ThirdPartyLeakScope mesa_leaks;
  auto window = detail::makeOffscreenWindow(o.width, o.height);
  const auto renderer = detail::addRenderer(window);
  vtkNew<vtkActor> actor;
  actor->SetMapper(mapper);
  actor->GetProperty()->SetPointSize(o.point_size);
  actor->GetProperty()->LightingOff();
  renderer->AddActor(actor);

  double metres_per_pixel = 0;
  const ViewFrame f = frameOf(o.view);
  if (o.view == View::Sensor) {
    vtkCamera* cam = renderer->GetActiveCamera();
    cam->ParallelProjectionOff();
    cam->SetPosition(0, 0, 0);
    cam->SetFocalPoint(0, 0, 1);
    cam->SetViewUp(0, 1, 0);
    cam->SetViewAngle(o.sensor_v_fov_rad * 180.0 / M_PI);
    renderer->ResetCameraClippingRange();
  } else {
    metres_per_pixel = fitParallelCamera(renderer, f, fit_pts, o.width, o.height);
  }
  if (lut && o.colour_bar) detail::addColourBar(renderer, lut, colourTitle(o.color));
  if (o.scale_bar && metres_per_pixel > 0) detail::addScaleBar(renderer, metres_per_pixel, o.width);
  detail::addTitle(renderer, o.title, o.height);
  detail::writeWindowPng(window, png_path);
}

void renderGrid(const Grid2D& grid, const std::vector<std::array<double, 2>>& path_m, const MapRenderOptions& o,
                const std::string& png_path) {
  const std::string what = "render " + png_path;
  detail::checkImageSize(o.width, o.height, what);
  checkGrid(grid, grid.cells.size(), what);
  checkPath(path_m, what);
  renderMap(grid, path_m, o, png_path,
            [&](std::size_t i) {
              switch (grid.cells[i]) {
                case Cell::Empty: return kCellEmpty;
                case Cell::Occupied: return kCellOccupied;
                default: return kCellUnknown;
              }
            },
            false);
}

void renderSafeMap(const Grid2D& geometry, const std::vector<ConfigClass>& classes,
                   const std::vector<std::array<double, 2>>& path_m, const MapRenderOptions& o,
                   const std::string& png_path) {
  const std::string what = "render " + png_path;
  detail::checkImageSize(o.width, o.height, what);
  checkGrid(geometry, classes.size(), what);
  checkPath(path_m, what);
  for (std::size_t i = 0; i < classes.size(); ++i)
    if (static_cast<unsigned>(classes[i]) > 3)
      throw InputError(what + ": cell " + std::to_string(i) + " has safe-map level " +
                       std::to_string(static_cast<unsigned>(classes[i])) +
                       ", expected 0 (collision) to 3 (unknown)");
  renderMap(geometry, path_m, o, png_path, [&](std::size_t i) { return safeLevelColour(classes[i]); }, true);
}

}  // namespace rangenav::viz
