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
#include <map>
#include <mutex>
#include <set>
#include <tuple>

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

/// Room kept free of data at the right (legends, colour bars) and the top (title) [px].
struct Margins {
  int right = 0;
  int top = 0;
};

/// Parallel camera looking along frame.forward that fits the given points' extents (in the
/// frame's right/up coordinates) with kViewFitFactor into the window minus the margins.
/// Returns metres per pixel.
double fitParallelCamera(vtkRenderer* renderer, const ViewFrame& f, const std::vector<Eigen::Vector3d>& pts,
                         int width, int height, Margins m = {}) {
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
  const int data_w = std::max(8, width - m.right), data_h = std::max(8, height - m.top);
  const double aspect = static_cast<double>(data_w) / data_h;
  double half_data = std::max((hi[1] - lo[1]) / 2, (hi[0] - lo[0]) / (2 * aspect)) * kViewFitFactor;
  if (!(half_data > 0)) half_data = 0.5;  // a single point: show a metre
  const double mpp = 2 * half_data / data_h;
  const double depth = std::max(hi[2] - lo[2], 1.0);
  // The data's centre sits in the middle of the data area: shift the view by half the margins.
  const Eigen::Vector3d centre = f.right * ((lo[0] + hi[0]) / 2 + m.right * mpp / 2) +
                                 f.up * ((lo[1] + hi[1]) / 2 + m.top * mpp / 2) + f.forward * (lo[2] + hi[2]) / 2;
  const Eigen::Vector3d eye = centre - f.forward * (depth + 1.0);
  vtkCamera* cam = renderer->GetActiveCamera();
  cam->ParallelProjectionOn();
  cam->SetPosition(eye.x(), eye.y(), eye.z());
  cam->SetFocalPoint(centre.x(), centre.y(), centre.z());
  cam->SetViewUp(f.up.x(), f.up.y(), f.up.z());
  cam->SetParallelScale(mpp * height / 2);
  cam->SetClippingRange(0.5, 2 * depth + 2.5);
  return mpp;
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
double fitMapCamera(vtkRenderer* renderer, double x0, double y0, double x1, double y1, int width, int height,
                    Margins m) {
  ViewFrame f{-Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::Zero()};
  f.right = f.forward.cross(f.up);  // = +x
  const std::vector<Eigen::Vector3d> corners = {{x0, y0, 0}, {x1, y1, 0}};
  return fitParallelCamera(renderer, f, corners, width, height, m);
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
  // Start and goal markers: a black square, a white ring, then the marker colour (colours no
  // map level or cell uses, so they stay visible on every background).
  const std::array<std::pair<std::array<double, 2>, Rgb8>, 2> ends = {std::make_pair(path_m.front(), kStartColour),
                                                                     std::make_pair(path_m.back(), kGoalColour)};
  const float size = 3 * width_px + 6;
  for (const auto& [p, colour] : ends)
    for (const auto& [grow, fill, z] : {std::make_tuple(6.0f, Rgb8{0, 0, 0}, 0.02), std::make_tuple(3.0f, kBackground, 0.03),
                                        std::make_tuple(0.0f, colour, 0.04)}) {
      vtkNew<vtkPoints> one;
      one->InsertNextPoint(p[0], p[1], z);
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
      detail::setColour(c, fill);
      a->GetProperty()->SetColor(c);
      a->GetProperty()->SetPointSize(size + grow);
      a->GetProperty()->LightingOff();
      renderer->AddActor(a);
    }
}

void checkPath(const std::vector<std::array<double, 2>>& path_m, const std::string& what) {
  for (std::size_t i = 0; i < path_m.size(); ++i)
    if (!std::isfinite(path_m[i][0]) || !std::isfinite(path_m[i][1]))
      throw InputError(what + ": path point " + std::to_string(i) + " is not finite");
}

/// One legend entry: a coloured square (with a black outline when `outlined`) and a name.
struct LegendEntry {
  std::string name;
  Rgb8 colour;
  bool outlined = false;
};

int legendFont(int height) { return std::max(11, std::min(16, height / 40)); }

/// Width of the legend box for these entries [px] (text width estimated from the font size).
int legendWidth(const std::vector<LegendEntry>& entries, int height) {
  std::size_t chars = 4;
  for (const auto& e : entries) chars = std::max(chars, e.name.size());
  const int font = legendFont(height);
  return static_cast<int>(0.62 * font * static_cast<double>(chars)) + font + 24;
}

void addRect(vtkRenderer* renderer, int ax, int ay, int bx, int by, const Rgb8& colour, bool outline) {
  vtkNew<vtkPoints> pts;
  pts->InsertNextPoint(ax, ay, 0);
  pts->InsertNextPoint(bx, ay, 0);
  pts->InsertNextPoint(bx, by, 0);
  pts->InsertNextPoint(ax, by, 0);
  vtkNew<vtkCellArray> cells;
  if (outline) {
    const vtkIdType loop[5] = {0, 1, 2, 3, 0};
    cells->InsertNextCell(5, loop);
  } else {
    const vtkIdType quad[4] = {0, 1, 2, 3};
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
  detail::setColour(c, colour);
  actor->GetProperty()->SetColor(c);
  renderer->AddActor2D(actor);
}

/// A legend box whose top-right corner is at (right, top) [px, from the lower left]: a white box
/// with a black outline, one coloured square and a black name per entry.
void addLegend(vtkRenderer* renderer, const std::vector<LegendEntry>& entries, int right, int top, int height) {
  if (entries.empty()) return;
  const int font = legendFont(height);
  const int line = font + 6, box_w = legendWidth(entries, height) - 10;
  const int box_h = static_cast<int>(entries.size()) * line + 10;
  const int x0 = right - box_w, y0 = top - box_h;
  addRect(renderer, x0, y0, x0 + box_w, y0 + box_h, kBackground, false);
  addRect(renderer, x0, y0, x0 + box_w, y0 + box_h, Rgb8{0, 0, 0}, true);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const int y = y0 + box_h - 5 - static_cast<int>(i + 1) * line;
    addRect(renderer, x0 + 6, y + 3, x0 + 6 + font, y + 3 + font, entries[i].colour, false);
    if (entries[i].outlined) addRect(renderer, x0 + 6, y + 3, x0 + 6 + font, y + 3 + font, Rgb8{0, 0, 0}, true);
    vtkNew<vtkTextActor> text;
    text->SetInput(entries[i].name.c_str());
    text->GetTextProperty()->SetFontSize(font);
    text->GetTextProperty()->SetColor(0, 0, 0);
    text->SetDisplayPosition(x0 + 12 + font, y + 3);
    renderer->AddActor2D(text);
  }
}

/// Height of the title band at the top [px] (0 without a title): the title's font plus room.
int titleBand(const std::string& title, int height) { return title.empty() ? 0 : std::max(12, height / 32) + 12; }

void renderMap(const Grid2D& g, const std::vector<std::array<double, 2>>& path_m, const MapRenderOptions& o,
               const std::string& png_path, const std::function<Rgb8(std::size_t)>& colourOf,
               std::vector<LegendEntry> legend) {
  if (o.legend && !path_m.empty()) {
    legend.push_back({"start", kStartColour, true});
    legend.push_back({"goal", kGoalColour, true});
  }
  const double map_w = g.width * g.resolution_m, map_h = g.height * g.resolution_m;
  int width = o.width, height = o.height;
  Margins m;
  m.top = titleBand(o.title, height);
  m.right = legend.empty() ? 0 : legendWidth(legend, height) + 10;
  if (o.fit_canvas) {
    // Shrink the canvas to the map's aspect (the margins stay), so no half of it is left empty.
    const double avail_w = width - m.right, avail_h = height - m.top, aspect = map_w / map_h;
    if (aspect > avail_w / avail_h) height = std::max(16, m.top + static_cast<int>(std::lround(avail_w / aspect)));
    else width = std::max(16, m.right + static_cast<int>(std::lround(avail_h * aspect)));
    // The legend must fit the height that is left.
    const int legend_h = static_cast<int>(legend.size()) * (legendFont(o.height) + 6) + 10;
    height = std::max(height, m.top + legend_h + 10);
  }
  std::lock_guard<std::mutex> lock(detail::renderMutex());
  const detail::ThirdPartyLeakScope mesa_leaks;
  auto window = detail::makeOffscreenWindow(width, height);
  const auto renderer = detail::addRenderer(window);
  addCells(renderer, g, colourOf);
  addPath(renderer, path_m, o.path_width);
  const double mpp =
      fitMapCamera(renderer, g.origin_m.x(), g.origin_m.y(), g.origin_m.x() + map_w, g.origin_m.y() + map_h, width, height, m);
  if (o.scale_bar) detail::addScaleBar(renderer, mpp, width - m.right);
  detail::addTitle(renderer, o.title, o.height);
  addLegend(renderer, legend, width - 8, height - m.top - 4, o.height);
  detail::writeWindowPng(window, png_path);
}

}  // namespace

Rgb8 paletteColour(std::uint32_t label) {
  if (label == 0) return kNoLabel;
  return kPalette[(label - 1) % 12];
}

std::vector<std::pair<std::uint32_t, Rgb8>> labelColours(const std::vector<std::uint32_t>& labels) {
  std::set<std::uint32_t> present(labels.begin(), labels.end());
  std::vector<std::pair<std::uint32_t, Rgb8>> out;
  std::set<std::uint32_t> slots;
  bool collide = false;
  for (std::uint32_t l : present)
    if (l != 0 && !slots.insert((l - 1) % 12).second) collide = true;
  std::size_t rank = 0;
  for (std::uint32_t l : present) {
    if (l == 0) {
      out.emplace_back(0, kNoLabel);
      continue;
    }
    if (!collide) {
      out.emplace_back(l, paletteColour(l));
    } else if (rank < 12) {
      out.emplace_back(l, kPalette[rank]);
    } else {
      // Past the palette: hues a golden angle apart, saturated and mid-bright (never grey or white).
      const double h = std::fmod(0.61803398875 * static_cast<double>(rank - 12) + 0.13, 1.0) * 6.0;
      const double sat = (rank % 2) ? 0.75 : 0.55, val = (rank % 3 == 0) ? 0.80 : 0.65;
      const int sector = static_cast<int>(h);
      const double f = h - sector, pp = val * (1 - sat), q = val * (1 - sat * f), t = val * (1 - sat * (1 - f));
      double r = val, g = t, b = pp;
      switch (sector % 6) {
        case 1: r = q, g = val, b = pp; break;
        case 2: r = pp, g = val, b = t; break;
        case 3: r = pp, g = q, b = val; break;
        case 4: r = t, g = pp, b = val; break;
        case 5: r = val, g = pp, b = q; break;
        default: break;
      }
      out.emplace_back(l, Rgb8{static_cast<std::uint8_t>(std::lround(255 * r)), static_cast<std::uint8_t>(std::lround(255 * g)),
                               static_cast<std::uint8_t>(std::lround(255 * b))});
    }
    ++rank;
  }
  return out;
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
  std::vector<LegendEntry> legend;
  std::map<std::uint32_t, Rgb8> label_colour;
  if (o.color == ColorBy::Label) {
    std::vector<std::uint32_t> drawn;
    drawn.reserve(keep.size());
    for (std::size_t i : keep) drawn.push_back((*labels)[i]);
    const auto colours = labelColours(drawn);
    for (const auto& [l, c] : colours) label_colour[l] = c;
    if (o.legend) {
      const std::size_t shown = std::min<std::size_t>(colours.size(), 24);
      for (std::size_t k = 0; k < shown; ++k)
        legend.push_back({colours[k].first == 0 ? "no label" : "label " + std::to_string(colours[k].first), colours[k].second});
      if (colours.size() > shown) legend.push_back({"+" + std::to_string(colours.size() - shown) + " more", kBackground});
    }
  }
  if (o.color == ColorBy::Label || o.color == ColorBy::Rgb) {
    vtkNew<vtkUnsignedCharArray> colours;
    colours->SetNumberOfComponents(3);
    colours->SetNumberOfTuples(static_cast<vtkIdType>(keep.size()));
    for (std::size_t k = 0; k < keep.size(); ++k) {
      const Rgb8 c = o.color == ColorBy::Label ? label_colour[(*labels)[keep[k]]] : (*rgb)[keep[k]];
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

  // Colour bar and legend sit in a margin at the right, beside the data, never over it.
  const bool bar = lut && o.colour_bar;
  Margins margins;
  if (bar) margins.right = std::max(120, o.width / 7);
  if (!legend.empty()) margins.right = legendWidth(legend, o.height) + 10;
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
    metres_per_pixel = fitParallelCamera(renderer, f, fit_pts, o.width, o.height, margins);
  }
  if (bar)
    detail::addColourBar(renderer, lut, colourTitle(o.color), 1.0 - (margins.right - 12.0) / o.width,
                         (margins.right - 24.0) / o.width);
  addLegend(renderer, legend, o.width - 8, o.height - titleBand(o.title, o.height) - 4, o.height);
  if (o.scale_bar && metres_per_pixel > 0) detail::addScaleBar(renderer, metres_per_pixel, o.width - margins.right);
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
            o.legend ? std::vector<LegendEntry>{{"free", kCellEmpty, true}, {"occupied", kCellOccupied, true},
                                                {"unknown", kCellUnknown, true}}
                     : std::vector<LegendEntry>{});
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
  std::vector<LegendEntry> legend;
  if (o.legend)
    for (ConfigClass c : {ConfigClass::Collision, ConfigClass::PhysicalSafe, ConfigClass::VisionSafe, ConfigClass::Unknown})
      legend.push_back({toString(c), safeLevelColour(c)});
  renderMap(geometry, path_m, o, png_path, [&](std::size_t i) { return safeLevelColour(classes[i]); }, legend);
}

}  // namespace rangenav::viz
