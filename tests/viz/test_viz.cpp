// viz: headless snapshots and charts. Every picture is read back with vtkPNGReader and checked
// against analytic expectations: image size, share of non-background pixels of a known scene,
// where the scene lands in the image, the palette's exact colours, the series drawn.
// No DISPLAY needed: ensureDisplay() starts a private Xvfb.
#include <gtest/gtest.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGReader.h>
#include <vtkPointData.h>
#include <vtkUnsignedCharArray.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <dirent.h>
#include <fstream>
#include <random>
#include <signal.h>
#include <sstream>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/Error.hpp"
#include "io/CloudIO.hpp"
#include "viz/Charts.hpp"
#include "viz/Display.hpp"
#include "viz/Render.hpp"

// Last: Xlib defines macros (Success, None, Bool, ...) that clash with Eigen and others.
#include <X11/Xlib.h>

using namespace rangenav;
using namespace rangenav::viz;

namespace {

/// A PNG read back: pixel (x, y) with y = 0 at the BOTTOM row (VTK's image convention).
struct Png {
  int width = 0, height = 0;
  std::vector<Rgb8> px;
  Rgb8 at(int x, int y) const { return px[static_cast<std::size_t>(y) * width + x]; }
};

Png readPng(const std::string& path) {
  vtkNew<vtkPNGReader> reader;
  EXPECT_TRUE(reader->CanReadFile(path.c_str())) << path;
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkImageData* img = reader->GetOutput();
  int dims[3];
  img->GetDimensions(dims);
  Png png;
  png.width = dims[0];
  png.height = dims[1];
  auto* scalars = vtkUnsignedCharArray::SafeDownCast(img->GetPointData()->GetScalars());
  if (scalars == nullptr) {
    ADD_FAILURE() << path << ": not 8-bit";
    return png;
  }
  const int comps = scalars->GetNumberOfComponents();
  png.px.resize(static_cast<std::size_t>(png.width) * png.height);
  for (std::size_t i = 0; i < png.px.size(); ++i)
    for (int c = 0; c < 3; ++c) png.px[i][c] = scalars->GetValue(static_cast<vtkIdType>(i) * comps + std::min(c, comps - 1));
  return png;
}

bool near(const Rgb8& a, const Rgb8& b, int tol) {
  for (int c = 0; c < 3; ++c)
    if (std::abs(int(a[c]) - int(b[c])) > tol) return false;
  return true;
}

/// Counts pixels in [x0, x1) x [y0, y1) (bottom-up y) satisfying pred.
template <class Pred>
std::size_t count(const Png& p, Pred pred, int x0 = 0, int y0 = 0, int x1 = -1, int y1 = -1) {
  if (x1 < 0) x1 = p.width;
  if (y1 < 0) y1 = p.height;
  std::size_t n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) n += pred(p.at(x, y)) ? 1 : 0;
  return n;
}

std::size_t nonBackground(const Png& p) {
  return count(p, [](const Rgb8& c) { return c != kBackground; });
}

std::string tmpDir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "rangenav_viz_" + name + "_" + std::to_string(::getpid());
  std::system(("rm -rf '" + d + "' && mkdir -p '" + d + "'").c_str());
  return d;
}

int countEntries(const std::string& dir) {
  int n = 0;
  if (DIR* d = ::opendir(dir.c_str())) {
    while (dirent* e = ::readdir(d))
      if (std::string(e->d_name) != "." && std::string(e->d_name) != "..") ++n;
    ::closedir(d);
  }
  return n;
}

bool exists(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0;
}

/// A dense grid of points on the rectangle p0 + s*u + t*v, s, t in [0, 1] (n x n points), as an
/// organized cloud with intensity = s.
OrganizedCloud plane(const Eigen::Vector3d& p0, const Eigen::Vector3d& u, const Eigen::Vector3d& v, int n) {
  OrganizedCloud c;
  c.rows = n;
  c.cols = n;
  for (int r = 0; r < n; ++r)
    for (int k = 0; k < n; ++k) {
      const double s = k / double(n - 1), t = r / double(n - 1);
      const Eigen::Vector3d p = p0 + s * u + t * v;
      c.points.push_back({float(p.x()), float(p.y()), float(p.z()), float(s)});
    }
  return c;
}

RenderOptions bare(int w, int h, View view) {
  RenderOptions o;
  o.width = w;
  o.height = h;
  o.view = view;
  o.colour_bar = false;
  o.scale_bar = false;
  o.legend = false;
  return o;
}

/// Centroid (x, y bottom-up) of the non-background pixels.
std::array<double, 2> centroid(const Png& p) {
  double sx = 0, sy = 0, n = 0;
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x)
      if (p.at(x, y) != kBackground) {
        sx += x + 0.5;
        sy += y + 0.5;
        n += 1;
      }
  return {sx / n, sy / n};
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Display

TEST(Display, StartsItsOwnXvfbWhenDisplayIsUnset) {
  if (::access("/usr/bin/Xvfb", X_OK) != 0) GTEST_SKIP() << "Xvfb not installed";
  stopOwnDisplay();
  ::unsetenv("DISPLAY");
  const DisplayInfo info = ensureDisplay();
  EXPECT_TRUE(info.started_xvfb);
  ASSERT_GT(info.xvfb_pid, 0);
  ASSERT_NE(std::getenv("DISPLAY"), nullptr);
  EXPECT_EQ(std::string(std::getenv("DISPLAY")), info.display);
  // An independent client gets in.
  Display* d = XOpenDisplay(info.display.c_str());
  ASSERT_NE(d, nullptr);
  XCloseDisplay(d);
  // A second call reuses it.
  EXPECT_EQ(ensureDisplay().xvfb_pid, info.xvfb_pid);
  // Stopping kills the server and unsets DISPLAY.
  stopOwnDisplay();
  EXPECT_EQ(std::getenv("DISPLAY"), nullptr);
  EXPECT_NE(::kill(info.xvfb_pid, 0), 0);
}

TEST(Display, MissingXvfbIsOneClearLine) {
  stopOwnDisplay();
  ::unsetenv("DISPLAY");
  DisplayOptions o;
  o.xvfb_path = "/nonexistent/bin/Xvfb";
  try {
    ensureDisplay(o);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("apt-get install xvfb"), std::string::npos) << m;
    EXPECT_NE(m.find("/nonexistent/bin/Xvfb"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
  // Rendering then fails the same way, leaving no file (ensureDisplay is called with defaults
  // there, so only check that the error type reaches the caller when nothing is reachable).
  EXPECT_EQ(std::getenv("DISPLAY"), nullptr);
}

TEST(Display, XvfbThatDiesAtOnceIsReported) {
  stopOwnDisplay();
  ::unsetenv("DISPLAY");
  DisplayOptions o;
  o.xvfb_path = "/bin/false";  // executable, exits 1 without reporting a display
  try {
    ensureDisplay(o);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("exited with status 1"), std::string::npos) << e.what();
  }
}

TEST(Display, UnreachableDisplayIsOneClearLine) {
  stopOwnDisplay();
  ASSERT_FALSE(exists("/tmp/.X11-unix/X987"));
  ::setenv("DISPLAY", ":987", 1);
  try {
    ensureDisplay();
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("':987'"), std::string::npos) << e.what();
  }
  ::unsetenv("DISPLAY");
}

// ---------------------------------------------------------------------------------------------
// Clouds

TEST(RenderCloud, FrontViewPlaneCoversItsAnalyticShareAndPlace) {
  const std::string dir = tmpDir("front");
  // Unit square in x, y at z = 2, plus one point at (3, 2, 2): the bounding box is 3 m x 2 m.
  OrganizedCloud c = plane({0, 0, 2}, {1, 0, 0}, {0, 1, 0}, 301);
  c.points.push_back({3, 2, 2, 0});
  c.cols += 0;  // unorganized extra point: keep rows*cols consistent by treating it as a flat list
  c.rows = 1;
  c.cols = static_cast<int>(c.points.size());
  const std::string png = dir + "/front.png";
  renderCloud(c, bare(600, 400, View::Front), png);
  const Png p = readPng(png);
  ASSERT_EQ(p.width, 600);
  ASSERT_EQ(p.height, 400);
  // Visible world: 3.3 m x 2.2 m (kViewFitFactor); the plane covers 1 m x 1 m of it.
  const double expected = 1.0 / (3 * kViewFitFactor) / (2 * kViewFitFactor);
  const double share = double(nonBackground(p)) / (600.0 * 400.0);
  EXPECT_NEAR(share, expected, 0.03 * expected) << share;
  // Looking along +z with y up, +x points to the left: the square sits in the right third,
  // bottom half. Image centre = bbox centre (1.5, 1); 400 px / 2.2 m.
  const double ppm = 400 / (2 * kViewFitFactor);
  const auto cen = centroid(p);
  EXPECT_NEAR(cen[0], 300 + (1.5 - 0.5) * ppm, 3.0);
  EXPECT_NEAR(cen[1], 200 - (1.0 - 0.5) * ppm, 3.0);
}

TEST(RenderCloud, TopViewLooksDownY) {
  const std::string dir = tmpDir("top");
  // A 2 m (x) by 1 m (z) floor patch at y = -0.5: in the top view it is 2 x 1 on screen.
  const OrganizedCloud c = plane({0, -0.5, 1}, {2, 0, 0}, {0, 0, 1}, 401);
  const std::string png = dir + "/top.png";
  renderCloud(c, bare(400, 400, View::Top), png);
  const Png p = readPng(png);
  ASSERT_EQ(p.width, 400);
  const double expected = (1 / kViewFitFactor) * (0.5 / kViewFitFactor);
  const double share = double(nonBackground(p)) / (400.0 * 400.0);
  EXPECT_NEAR(share, expected, 0.03 * expected);
  // The same patch in the front view is seen edge-on: a thin line.
  renderCloud(c, bare(400, 400, View::Front), png);
  EXPECT_LT(double(nonBackground(readPng(png))) / (400.0 * 400.0), 0.03);
}

TEST(RenderCloud, SensorViewUsesTheScannerFieldOfView) {
  const std::string dir = tmpDir("sensor");
  // A 0.6 m square centred on the optical axis at z = 2: its share of the picture follows from
  // the vertical view angle V alone (square image): (0.3 / (2 tan(V/2)))^2.
  const OrganizedCloud c = plane({-0.3, -0.3, 2}, {0.6, 0, 0}, {0, 0.6, 0}, 401);
  RenderOptions o = bare(500, 500, View::Sensor);
  o.sensor_v_fov_rad = 37.68 * M_PI / 180;
  const std::string png = dir + "/sensor.png";
  renderCloud(c, o, png);
  const Png p = readPng(png);
  const double f = 0.3 / (2 * std::tan(o.sensor_v_fov_rad / 2));
  const double share = double(nonBackground(p)) / (500.0 * 500.0);
  EXPECT_NEAR(share, f * f, 0.03 * f * f);
  const auto cen = centroid(p);
  EXPECT_NEAR(cen[0], 250, 2.0);
  EXPECT_NEAR(cen[1], 250, 2.0);
  // A wider view angle shrinks it.
  o.sensor_v_fov_rad *= 2;
  renderCloud(c, o, png);
  EXPECT_LT(double(nonBackground(readPng(png))) / (500.0 * 500.0), 0.5 * share);
}

TEST(RenderCloud, LabelsAreDrawnInThePaletteColours) {
  const std::string dir = tmpDir("labels");
  const OrganizedCloud c = plane({0, 0, 2}, {1, 0, 0}, {0, 1, 0}, 201);
  std::vector<std::uint32_t> labels(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) labels[i] = c.points[i].x < 0.5f ? 1 : 5;
  RenderOptions o = bare(400, 400, View::Front);
  o.color = ColorBy::Label;
  const std::string png = dir + "/labels.png";
  renderCloud(c, o, png, &labels);
  const Png p = readPng(png);
  // x < 0.5 is the right half of the square on screen (x points left).
  EXPECT_EQ(p.at(300, 200), paletteColour(1));
  EXPECT_EQ(p.at(100, 200), paletteColour(5));
  const std::size_t n1 = count(p, [](const Rgb8& px) { return px == paletteColour(1); });
  const std::size_t n5 = count(p, [](const Rgb8& px) { return px == paletteColour(5); });
  const double square = 400.0 * 400.0 / (kViewFitFactor * kViewFitFactor);
  EXPECT_NEAR(n1 / square, 0.5, 0.02);
  EXPECT_NEAR(n5 / square, 0.5, 0.02);
  EXPECT_EQ(n1 + n5, nonBackground(p));  // nothing else drawn, no blending
  // Palette: label 0 is grey, distinct colours for 1..12, then it repeats.
  EXPECT_EQ(paletteColour(0), kNoLabel);
  for (std::uint32_t a = 1; a <= 12; ++a) {
    EXPECT_NE(paletteColour(a), kBackground);
    for (std::uint32_t b = a + 1; b <= 12; ++b) EXPECT_NE(paletteColour(a), paletteColour(b));
  }
  EXPECT_EQ(paletteColour(13), paletteColour(1));
}

TEST(RenderCloud, LabelsThatShareAPaletteSlotGetDistinctColoursAndALegendBesideThePoints) {
  // Labels 1 and 13 share palette slot 1: the render gives them different colours, and the
  // legend sits in a margin at the right, so every point is still drawn.
  const std::string dir = tmpDir("labels_legend");
  const OrganizedCloud c = plane({0, 0, 2}, {1, 0, 0}, {0, 1, 0}, 201);
  std::vector<std::uint32_t> labels(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) labels[i] = c.points[i].x < 0.5f ? 1 : 13;
  const auto colours = labelColours(labels);
  ASSERT_EQ(colours.size(), 2u);
  EXPECT_NE(colours[0].second, colours[1].second);
  RenderOptions o = bare(600, 400, View::Front);
  o.color = ColorBy::Label;
  o.legend = true;
  const std::string png = dir + "/labels.png";
  renderCloud(c, o, png, &labels);
  const Png p = readPng(png);
  const auto n = [&](const Rgb8& col) { return count(p, [&](const Rgb8& px) { return px == col; }); };
  const std::size_t n1 = n(colours[0].second), n13 = n(colours[1].second);
  EXPECT_NEAR(double(n1) / n13, 1.0, 0.05);
  EXPECT_GT(n1, 20000u);
  // No point is right of the margin's edge except the legend's squares.
  std::size_t right_of_margin = 0;
  for (int y = 0; y < p.height; ++y)
    for (int x = 450; x < p.width; ++x) right_of_margin += p.at(x, y) == colours[0].second;
  EXPECT_LT(right_of_margin, 400u);  // the legend square only (font x font px)
  EXPECT_GT(right_of_margin, 50u);
  // Many labels: all distinct.
  std::vector<std::uint32_t> many(40);
  for (std::uint32_t k = 0; k < 40; ++k) many[k] = 3 * k + 1;
  const auto mc = labelColours(many);
  ASSERT_EQ(mc.size(), 40u);
  for (std::size_t a = 0; a < mc.size(); ++a) {
    EXPECT_NE(mc[a].second, kNoLabel);
    EXPECT_NE(mc[a].second, kBackground);
    for (std::size_t b = a + 1; b < mc.size(); ++b) EXPECT_NE(mc[a].second, mc[b].second) << a << " " << b;
  }
}

TEST(RenderCloud, ColourBarBesideTheDataInTheTopView) {
  // A 4 m x 3 m floor seen from the top fills a 4:3 canvas: without a margin its right edge
  // would run under the colour bar. The bar gets a margin of max(120, W/7) px at the right and
  // the data is fitted into the rest: a band of columns between the two stays empty.
  const std::string dir = tmpDir("bar_top");
  const OrganizedCloud c = plane({-2, 0, 1}, {4, 0, 0}, {0, 0, 3}, 401);
  RenderOptions o = bare(800, 600, View::Top);
  o.color = ColorBy::Intensity;
  o.colour_bar = true;
  const std::string png = dir + "/bar.png";
  renderCloud(c, o, png);
  const Png p = readPng(png);
  const int margin = std::max(120, 800 / 7), data_w = 800 - margin;
  const double box_w = data_w / kViewFitFactor;  // the floor's width on screen [px]
  std::size_t in_gap = 0, in_box = 0;
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x) {
      const bool bg = p.at(x, y) == kBackground;
      if (x > data_w / 2 + box_w / 2 + 4 && x < 800 - margin + 10) in_gap += !bg;
      if (std::abs(x - data_w / 2.0) < box_w / 2 - 4 && std::abs(y - 300.0) < box_w * 0.75 / 2 - 4) in_box += !bg;
    }
  EXPECT_EQ(in_gap, 0u);
  EXPECT_GT(double(in_box), 0.97 * (box_w - 8) * (box_w * 0.75 - 8));
}

TEST(RenderCloud, HeightRampAndResidualDivergingMap) {
  const std::string dir = tmpDir("height");
  const OrganizedCloud c = plane({0, 0, 2}, {1, 0, 0}, {0, 1, 0}, 201);
  RenderOptions o = bare(400, 400, View::Front);
  const std::string png = dir + "/h.png";
  renderCloud(c, o, png);
  Png p = readPng(png);
  // Height = y: blue at the bottom of the square, red at the top.
  const Rgb8 low = p.at(200, 25), high = p.at(200, 375);
  EXPECT_GT(low[2], low[0]);
  EXPECT_GT(high[0], high[2]);
  // Residual +-: left of the screen (x > 0.5) positive = red, right negative = blue.
  std::vector<float> res(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) res[i] = (c.points[i].x - 0.5f) * 0.01f;
  o.color = ColorBy::Residual;
  renderCloud(c, o, png, nullptr, &res);
  p = readPng(png);
  EXPECT_GT(p.at(40, 200)[0], p.at(40, 200)[2] + 50);
  EXPECT_GT(p.at(360, 200)[2], p.at(360, 200)[0] + 50);
  // NaN residuals are not drawn.
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c.points[i].y > 0.5f) res[i] = NAN;
  renderCloud(c, o, png, nullptr, &res);
  EXPECT_EQ(count(readPng(png), [](const Rgb8& px) { return px != kBackground; }, 0, 300, 400, 400), 0u);
}

TEST(RenderCloud, ColourBarScaleBarAndTitleAreDrawn) {
  const std::string dir = tmpDir("bars");
  const OrganizedCloud c = plane({0, 0, 2}, {1, 0, 0}, {0, 1, 0}, 101);
  RenderOptions o = bare(500, 400, View::Front);
  const std::string a = dir + "/bare.png", b = dir + "/full.png";
  o.point_size = 3;
  renderCloud(c, o, a);
  o.colour_bar = true;
  o.scale_bar = true;
  o.title = "a title";
  renderCloud(c, o, b);
  const Png pa = readPng(a), pb = readPng(b);
  auto black = [](const Rgb8& px) { return px[0] < 60 && px[1] < 60 && px[2] < 60; };
  // The colour bar on the right (x > 0.88 w), the scale bar bottom left, the title top centre.
  const int right = int(0.88 * 500);
  EXPECT_GT(count(pb, [](const Rgb8& px) { return px != kBackground; }, right, 0, 500, 400),
            count(pa, [](const Rgb8& px) { return px != kBackground; }, right, 0, 500, 400) + 200);
  EXPECT_EQ(count(pa, black, 0, 0, 200, 40), 0u);
  EXPECT_GT(count(pb, black, 0, 0, 200, 40), 100u);
  EXPECT_GT(count(pb, black, 150, 370, 350, 400), 20u);
  // The scale bar is the largest 1/2/5 x 10^k m below a fifth of the width: 400 px <-> 1.1 m,
  // so a fifth of 500 px is 0.275 m and the bar is 0.2 m = 72.7 px long (plus its 3 px line
  // caps); its row (y = 20) is black over that length.
  const double ppm = 400 / (1 * kViewFitFactor);
  const int bar_len = static_cast<int>(count(pb, black, 0, 20, 500, 21));
  EXPECT_NEAR(bar_len, 0.2 * ppm + 3, 3);
}

TEST(RenderCloud, SizeIsWhatWasAskedAndNothingIsLeftOnError) {
  const std::string dir = tmpDir("size");
  const OrganizedCloud c = plane({0, 0, 2}, {1, 0, 0}, {0, 1, 0}, 21);
  RenderOptions o = bare(333, 217, View::Iso);
  renderCloud(c, o, dir + "/odd.png");
  const Png p = readPng(dir + "/odd.png");
  EXPECT_EQ(p.width, 333);
  EXPECT_EQ(p.height, 217);
  EXPECT_GT(nonBackground(p), 1000u);
  EXPECT_EQ(countEntries(dir), 1);  // no temporaries left
  // Bad arguments: InputError, no file.
  o.color = ColorBy::Label;
  EXPECT_THROW(renderCloud(c, o, dir + "/x.png"), InputError);
  std::vector<std::uint32_t> short_labels(3, 1);
  EXPECT_THROW(renderCloud(c, o, dir + "/x.png", &short_labels), InputError);
  o.color = ColorBy::Residual;
  EXPECT_THROW(renderCloud(c, o, dir + "/x.png"), InputError);
  o.color = ColorBy::Height;
  o.width = 4;
  EXPECT_THROW(renderCloud(c, o, dir + "/x.png"), InputError);
  OrganizedCloud empty = c;
  for (auto& q : empty.points) q.x = NAN;
  EXPECT_THROW(renderCloud(empty, bare(100, 100, View::Iso), dir + "/x.png"), InputError);
  EXPECT_EQ(countEntries(dir), 1);
  // An unwritable target: IoError, nothing left behind.
  EXPECT_THROW(renderCloud(c, bare(100, 100, View::Iso), dir + "/missing/x.png"), IoError);
  EXPECT_EQ(countEntries(dir), 1);
  EXPECT_THROW(colorByFromString("heat", "--color"), InputError);
  EXPECT_THROW(viewFromString("side", "--view"), InputError);
  EXPECT_EQ(viewFromString("sensor", "--view"), View::Sensor);
}

// ---------------------------------------------------------------------------------------------
// Maps

TEST(RenderGrid, OccupiedCellsAndPathWhereTheyBelong) {
  const std::string dir = tmpDir("grid");
  Grid2D g(40, 20, 0.1, Cell::Empty);  // 4 m x 2 m
  g.origin_m = {-1, -2};
  for (int r = 0; r < 10; ++r)
    for (int k = 0; k < 10; ++k) g.at(k, r) = Cell::Occupied;  // lower-left 1 m x 1 m
  for (int r = 10; r < 20; ++r) g.at(39, r) = Cell::Unknown;   // a column at the right edge, top half
  MapRenderOptions o;
  o.width = 800;
  o.height = 400;
  o.scale_bar = false;
  o.legend = false;
  o.fit_canvas = false;
  const std::string png = dir + "/grid.png";
  renderGrid(g, {}, o, png);
  Png p = readPng(png);
  ASSERT_EQ(p.width, 800);
  ASSERT_EQ(p.height, 400);
  const double fill = 1 / (kViewFitFactor * kViewFitFactor);  // the grid's share of the image
  const double occupied = double(count(p, [](const Rgb8& c) { return c == kCellOccupied; })) / (800 * 400);
  const double unknown = double(count(p, [](const Rgb8& c) { return c == kCellUnknown; })) / (800 * 400);
  EXPECT_NEAR(occupied, fill * 100 / 800, 0.02 * fill * 100 / 800);
  EXPECT_NEAR(unknown, fill * 10 / 800, 0.1 * fill * 10 / 800);
  // Occupied block: lower left of the map (x right, y up).
  EXPECT_EQ(p.at(int(400 - 1.5 * 400 / 2.2), int(200 - 0.5 * 400 / 2.2)), kCellOccupied);
  EXPECT_EQ(p.at(int(400 + 1.5 * 400 / 2.2), int(200 - 0.5 * 400 / 2.2)), kCellEmpty);
  // A straight path across the empty top half: about its length x width in path colour.
  const std::vector<std::array<double, 2>> path = {{-0.5, -0.5}, {2.5, -0.5}};
  renderGrid(g, path, o, png);
  p = readPng(png);
  const double ppm = 400 / 2.2;
  const double path_px = double(count(p, [](const Rgb8& c) { return near(c, kPathColour, 2); }));
  EXPECT_GT(path_px, 0.7 * 3.0 * ppm * o.path_width);
  EXPECT_LT(path_px, 1.3 * 3.0 * ppm * o.path_width);
  EXPECT_TRUE(near(p.at(int(400 + 0.5 * ppm), int(200 + 0.5 * ppm)), kPathColour, 2));
  // Bad input.
  Grid2D bad = g;
  bad.cells.pop_back();
  EXPECT_THROW(renderGrid(bad, {}, o, png), InputError);
  EXPECT_THROW(renderGrid(g, {{0, NAN}}, o, png), InputError);
}

TEST(RenderSafeMap, FourLevelsInTheirQuadrants) {
  const std::string dir = tmpDir("safe");
  Grid2D geom(20, 20, 0.25);  // 5 m x 5 m
  std::vector<ConfigClass> levels(400);
  for (int r = 0; r < 20; ++r)
    for (int k = 0; k < 20; ++k) levels[geom.index(k, r)] = static_cast<ConfigClass>((r >= 10) * 2 + (k >= 10));
  MapRenderOptions o;
  o.width = o.height = 440;
  o.scale_bar = false;
  o.title = "";
  o.legend = false;
  const std::string png = dir + "/safe.png";
  renderSafeMap(geom, levels, {}, o, png);
  const Png p = readPng(png);
  ASSERT_EQ(p.width, 440);
  // Quadrant centres: grid spans 20..420 px; quadrant centres at 120 and 320.
  EXPECT_EQ(p.at(120, 120), safeLevelColour(ConfigClass::Collision));
  EXPECT_EQ(p.at(320, 120), safeLevelColour(ConfigClass::PhysicalSafe));
  EXPECT_EQ(p.at(120, 320), safeLevelColour(ConfigClass::VisionSafe));
  EXPECT_EQ(p.at(320, 320), safeLevelColour(ConfigClass::Unknown));
  // Each quadrant holds (200 px)^2 of its colour.
  const double q = 200.0 * 200.0;
  for (ConfigClass c : {ConfigClass::Collision, ConfigClass::PhysicalSafe, ConfigClass::VisionSafe, ConfigClass::Unknown})
    EXPECT_NEAR(count(p, [&](const Rgb8& px) { return px == safeLevelColour(c); }) / q, 1.0, 0.03) << toString(c);
  levels[5] = static_cast<ConfigClass>(7);
  EXPECT_THROW(renderSafeMap(geom, levels, {}, o, png), InputError);
}

TEST(RenderSafeMap, LegendAndTitleBesideTheMapAndMarkersStandOut) {
  // With the legend and a title, every cell is still drawn in full (nothing covers the map),
  // and the start and goal markers use colours no level uses, ringed in black and white.
  const std::string dir = tmpDir("safe_legend");
  Grid2D geom(20, 20, 0.25);
  std::vector<ConfigClass> levels(400, ConfigClass::VisionSafe);
  for (int r = 0; r < 20; ++r)
    for (int k = 0; k < 20; ++k) levels[geom.index(k, r)] = static_cast<ConfigClass>((r >= 10) * 2 + (k >= 10));
  MapRenderOptions o;
  o.width = o.height = 600;
  o.scale_bar = true;
  o.title = "safe map";
  const std::string png = dir + "/safe.png";
  // Start on vision safe (upper left), goal on collision (lower left).
  renderSafeMap(geom, levels, {{1.25, 3.75}, {1.25, 1.25}}, o, png);
  const Png p = readPng(png);
  // The canvas keeps the map square: the legend's margin is added to the map's width.
  EXPECT_GT(p.width, p.height);
  EXPECT_LE(p.width, 600);
  // The cells' colour counts are equal: the legend covers none of them (the path covers a
  // strip of the two left quadrants only).
  const auto n = [&](ConfigClass c) { return count(p, [&](const Rgb8& px) { return px == safeLevelColour(c); }); };
  EXPECT_NEAR(double(n(ConfigClass::PhysicalSafe)) / n(ConfigClass::Unknown), 1.0, 0.02);
  EXPECT_GT(n(ConfigClass::Unknown), 1000u);
  for (const Rgb8& marker : {kStartColour, kGoalColour}) {
    for (ConfigClass c : {ConfigClass::Collision, ConfigClass::PhysicalSafe, ConfigClass::VisionSafe, ConfigClass::Unknown})
      EXPECT_NE(marker, safeLevelColour(c));
    for (const Rgb8& cell : {kCellEmpty, kCellOccupied, kCellUnknown, kPathColour}) EXPECT_NE(marker, cell);
    // Marker pixels: on the map and in the legend.
    EXPECT_GT(count(p, [&](const Rgb8& px) { return px == marker; }), 2u * 20) << int(marker[0]);
  }
}

TEST(RenderGrid, CanvasFollowsTheMapAspect) {
  const std::string dir = tmpDir("grid_aspect");
  Grid2D g(100, 25, 0.1, Cell::Empty);  // 10 m x 2.5 m
  MapRenderOptions o;  // 900 x 900 asked
  o.legend = false;
  o.scale_bar = false;
  const std::string png = dir + "/wide.png";
  renderGrid(g, {}, o, png);
  Png p = readPng(png);
  EXPECT_EQ(p.width, 900);
  EXPECT_NEAR(p.height, 900 / 4.0, 2);
  // The white cells fill the canvas up to kViewFitFactor.
  const double white = double(count(p, [](const Rgb8& c) { return c == kCellEmpty; })) / (p.width * p.height);
  EXPECT_NEAR(white, 1.0, 0.02);  // background is white too: all of it
  Grid2D tall(25, 100, 0.1, Cell::Occupied);
  renderGrid(tall, {}, o, png);
  p = readPng(png);
  EXPECT_EQ(p.height, 900);
  EXPECT_NEAR(p.width, 900 / 4.0, 2);
  const double black = double(count(p, [](const Rgb8& c) { return c == kCellOccupied; })) / (p.width * p.height);
  EXPECT_NEAR(black, 1 / (kViewFitFactor * kViewFitFactor), 0.03);
}

// ---------------------------------------------------------------------------------------------
// Charts

TEST(Charts, LineAndScatterSeriesAreDrawnInPaletteColours) {
  const std::string dir = tmpDir("chart");
  ChartSpec spec;
  spec.title = "range vs distance";
  spec.x_label = "distance [m]";
  spec.y_label = "range [units]";
  spec.width = 700;
  spec.height = 420;
  Series line{"fit", {}, {}, false}, dots{"medians", {}, {}, true};
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 10);
  for (int i = 0; i <= 20; ++i) {
    const double z = 0.5 + 0.1 * i;
    line.x.push_back(z);
    line.y.push_back(480 * z - 200);
    dots.x.push_back(z);
    dots.y.push_back(480 * z - 200 + noise(rng));
  }
  spec.series = {line};
  const std::string png = dir + "/c.png";
  plotChart(spec, png);
  Png p = readPng(png);
  ASSERT_EQ(p.width, 700);
  ASSERT_EQ(p.height, 420);
  const std::size_t line_px = count(p, [](const Rgb8& c) { return near(c, paletteColour(1), 30); });
  EXPECT_GT(line_px, 400u);  // a 2 px line across most of the plot
  EXPECT_EQ(count(p, [](const Rgb8& c) { return near(c, paletteColour(2), 20); }), 0u);
  spec.series = {line, dots};
  plotChart(spec, png);
  p = readPng(png);
  EXPECT_GT(count(p, [](const Rgb8& c) { return near(c, paletteColour(2), 30); }), 21u * 10);
  // Errors: mismatched lengths, nothing finite.
  spec.series[1].y.pop_back();
  EXPECT_THROW(plotChart(spec, png), InputError);
  spec.series = {Series{"nan", {NAN}, {1.0}, false}};
  EXPECT_THROW(plotChart(spec, png), InputError);
}

TEST(Charts, HistogramBarsFollowTheCounts) {
  const std::string dir = tmpDir("hist");
  // Values 0..9 with counts 1, 2, ..., 10: bar area grows with the count, so the right half of
  // the bars holds more bar pixels than the left.
  std::vector<double> values;
  for (int b = 0; b < 10; ++b)
    for (int k = 0; k <= b; ++k) values.push_back(b + 0.5);
  values.push_back(NAN);  // ignored
  const std::string png = dir + "/h.png";
  plotHistogram("residuals", "residual [mm]", values, 10, png, 600, 400);
  const Png p = readPng(png);
  ASSERT_EQ(p.width, 600);
  ASSERT_EQ(p.height, 400);
  auto bar = [](const Rgb8& c) { return near(c, paletteColour(1), 30); };
  const std::size_t left = count(p, bar, 0, 0, 300, 400), right = count(p, bar, 300, 0, 600, 400);
  EXPECT_GT(left, 1000u);
  // Counts 1..5 vs 6..10: 15 vs 40.
  EXPECT_NEAR(double(right) / left, 40.0 / 15.0, 0.5);
  EXPECT_THROW(plotHistogram("t", "x", values, 0, png), InputError);
  EXPECT_THROW(plotHistogram("t", "x", {NAN}, 5, png), InputError);
}

TEST(Charts, ImageMapDivergesAboutZeroAndGreysOutNaN) {
  const std::string dir = tmpDir("map");
  const int rows = 40, cols = 80;
  std::vector<double> v(rows * cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) v[r * cols + c] = r < 10 ? NAN : (c < 40 ? -0.002 : 0.003);
  const std::string png = dir + "/m.png";
  plotImageMap(v, rows, cols, "residual map", "residual [m]", png, 800, 500);
  const Png p = readPng(png);
  ASSERT_EQ(p.width, 800);
  ASSERT_EQ(p.height, 500);
  // Image: 80 x 40 cells in the left 80 % (640 px wide => 8 px per cell, 320 px tall), centred.
  const int x0 = 0, ymid = 250;
  const Rgb8 neg = p.at(x0 + 160, ymid - 40), pos = p.at(x0 + 480, ymid - 40);
  EXPECT_GT(neg[2], neg[0] + 50) << int(neg[0]) << "," << int(neg[2]);
  EXPECT_GT(pos[0], pos[2] + 50) << int(pos[0]) << "," << int(pos[2]);
  // Row 0 is at the top: the NaN rows (0..9) are the top quarter of the image, dark grey.
  EXPECT_TRUE(near(p.at(x0 + 320, ymid + 140), Rgb8{90, 90, 90}, 3));
  EXPECT_THROW(plotImageMap(v, rows, cols + 1, "t", "c", png), InputError);
}

// ---------------------------------------------------------------------------------------------
// The CLI

namespace {
int runCli(const std::string& args, std::string* err = nullptr) {
  const std::string e = ::testing::TempDir() + "rangenav_viz_cli_" + std::to_string(::getpid()) + ".err";
  const int rc = std::system((std::string(RANGENAV_CLI) + " " + args + " >/dev/null 2>" + e).c_str());
  if (err) {
    std::ifstream in(e);
    std::stringstream ss;
    ss << in.rdbuf();
    *err = ss.str();
  }
  std::remove(e.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}
}  // namespace

TEST(Cli, RenderRangeImageCloudAndTruth) {
  const std::string dir = tmpDir("cli");
  ASSERT_EQ(runCli("simulate --scene flat-target:1.5 -o " + dir + "/t.range --truth " + dir + "/t.truth.pcd"), 0);
  // A range image is projected through the model first.
  ASSERT_EQ(runCli("render " + dir + "/t.range -o " + dir + "/a.png --size 320x240 --view front"), 0);
  Png p = readPng(dir + "/a.png");
  EXPECT_EQ(p.width, 320);
  EXPECT_EQ(p.height, 240);
  EXPECT_GT(nonBackground(p), 320u * 240 / 4);
  // Truth by label; sensor view.
  ASSERT_EQ(runCli("render " + dir + "/t.truth.pcd -o " + dir + "/b.png --size 200x150 --color label --view sensor"), 0);
  p = readPng(dir + "/b.png");
  EXPECT_EQ(p.width, 200);
  EXPECT_GT(count(p, [](const Rgb8& c) { return c == paletteColour(1); }), 1000u);
  // Bad usage: exit 2, one line, no output.
  std::string err;
  EXPECT_EQ(runCli("render " + dir + "/t.range -o " + dir + "/c.png --color heat", &err), 2);
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_EQ(runCli("render " + dir + "/t.range -o " + dir + "/c.png --size 320", &err), 2);
  EXPECT_EQ(runCli("render " + dir + "/t.range -o " + dir + "/c.png --color label", &err), 2);
  EXPECT_NE(err.find("label"), std::string::npos) << err;
  EXPECT_EQ(runCli("render " + dir + "/t.range -o " + dir + "/c.txt", &err), 2);
  EXPECT_FALSE(exists(dir + "/c.png"));
  // No X server reachable and no Xvfb: one line naming what to install (simulated by a DISPLAY
  // that does not exist, since the Xvfb path is fixed in the CLI).
  EXPECT_EQ(std::system(("DISPLAY=:986 " + std::string(RANGENAV_CLI) + " render " + dir + "/t.range -o " + dir +
                         "/d.png >/dev/null 2>&1").c_str()) >> 8, 2);
  EXPECT_FALSE(exists(dir + "/d.png"));
}
