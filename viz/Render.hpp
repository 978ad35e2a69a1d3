#pragma once
/// \file Render.hpp
/// Headless snapshots with VTK: organized clouds, occupancy grids with paths, and the safe map.
/// VTK-free header. Every function calls ensureDisplay() first (an X server is needed even
/// offscreen), renders offscreen and writes the PNG atomically (temporary file, then rename).
/// Calls are serialized by a process-wide mutex (one VTK window at a time), so they are safe to
/// call from worker threads. Errors: IoError (no display, PNG not writable), InputError (bad
/// arguments such as a label array of the wrong size, or nothing to draw).
#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/Cloud.hpp"
#include "mapping/Grid2D.hpp"
#include "planning/CSpace.hpp"

namespace rangenav::viz {

using Rgb8 = std::array<std::uint8_t, 3>;

/// Background of every cloud and map snapshot (white; text and scale bar are black).
constexpr Rgb8 kBackground = {255, 255, 255};

/// Fixed categorical palette (12 colours, Paul Tol's "muted" + "bright" sets, none white or grey).
/// Label 0 means "none" and is drawn in kNoLabel; label k > 0 gets paletteColour(k).
constexpr Rgb8 kNoLabel = {170, 170, 170};
Rgb8 paletteColour(std::uint32_t label);
/// The colour of every distinct label in `labels` (sorted by label): paletteColour(label) when
/// the labels present get distinct palette colours that way, else the palette in label order,
/// then generated hues past 12 labels, so no two labels present share a colour. Label 0: kNoLabel.
std::vector<std::pair<std::uint32_t, Rgb8>> labelColours(const std::vector<std::uint32_t>& labels);

enum class ColorBy {
  Height,     ///< y, the scanner's up axis [m] (colour bar)
  Intensity,  ///< the cloud's intensity (colour bar); points without intensity are grey
  Label,      ///< per-point label, categorical palette (0 = none, grey)
  Residual,   ///< per-point residual [m], diverging map symmetric about 0 (colour bar)
  Rgb         ///< per-point colour
};
enum class View {
  Front,  ///< orthographic, looking along +z of the scanner frame (y up)
  Top,    ///< orthographic, looking down along -y (scanner frame), +z up in the image
  Iso,    ///< orthographic, from behind, above and to the side of the scanner
  Sensor  ///< perspective, from the scanner origin along +z with the scanner's vertical FOV
};

/// "height" | "intensity" | "label" | "residual" | "rgb"; InputError naming `where` otherwise.
ColorBy colorByFromString(const std::string& s, const std::string& where);
/// "front" | "top" | "iso" | "sensor"; InputError naming `where` otherwise.
View viewFromString(const std::string& s, const std::string& where);

struct RenderOptions {
  int width = 1024;                 ///< [px]
  int height = 768;                 ///< [px]
  ColorBy color = ColorBy::Height;
  View view = View::Iso;
  bool colour_bar = true;           ///< scalar bar for height / intensity / residual
  bool scale_bar = true;            ///< a "nice" length bar (orthographic views only)
  std::string title;                ///< drawn at the top when not empty
  float point_size = 2;             ///< [px]
  double sensor_v_fov_rad = 0.6576; ///< [rad] vertical view angle of View::Sensor (Perceptron 5000: 37.68 deg)
  bool legend = true;               ///< ColorBy::Label: a legend of the labels, beside the data
};

/// The orthographic views fit the bounding box of the finite points, seen from the view
/// direction, into the image with this factor of room (5 % margin on each side).
constexpr double kViewFitFactor = 1.1;

/// Renders the finite points of `cloud` (NaN points are skipped) to a PNG of width x height.
/// labels: one per point, for ColorBy::Label (required then). residual_m: one per point [m], for
/// ColorBy::Residual (required then; NaN residuals are not drawn). rgb: one per point, for
/// ColorBy::Rgb (required then). InputError if the needed array is missing or has the wrong
/// size, or if no point is finite.
void renderCloud(const OrganizedCloud& cloud, const RenderOptions& options, const std::string& png_path,
                 const std::vector<std::uint32_t>* labels = nullptr, const std::vector<float>* residual_m = nullptr,
                 const std::vector<Rgb8>* rgb = nullptr);

struct MapRenderOptions {
  int width = 900;          ///< [px]
  int height = 900;         ///< [px]
  std::string title;        ///< drawn at the top when not empty
  bool scale_bar = true;    ///< a "nice" length bar in metres
  float path_width = 3;     ///< [px] line width of the path
  bool legend = true;       ///< a legend (cell states or safe-map levels, start and goal) beside the map
  bool fit_canvas = true;   ///< shrink width or height to the map's aspect (the size is then at most width x height)
};

/// Colours of the occupancy grid image.
constexpr Rgb8 kCellUnknown = {128, 128, 128};
constexpr Rgb8 kCellEmpty = {255, 255, 255};
constexpr Rgb8 kCellOccupied = {0, 0, 0};
/// Colour of paths.
constexpr Rgb8 kPathColour = {0, 90, 255};
/// Start and goal markers (drawn with a black and a white ring): colours no map level or cell uses.
constexpr Rgb8 kStartColour = {0, 210, 230};
constexpr Rgb8 kGoalColour = {210, 0, 210};

/// Renders a Grid2D top-down (x right, y up, in the world frame) with an optional path
/// (world coordinates [m]; empty = none). The grid fills the image up to kViewFitFactor.
void renderGrid(const Grid2D& grid, const std::vector<std::array<double, 2>>& path_m,
                const MapRenderOptions& options, const std::string& png_path);

/// Colour of a safe-map level: planning's one palette (safeMapColour, as in the `.ppm` safe map).
inline Rgb8 safeLevelColour(ConfigClass c) { return safeMapColour(c); }

/// Renders a classified map: `classes` holds one ConfigClass per cell of `geometry`
/// (row-major, same layout as geometry.cells; geometry.cells itself is not used), with an
/// optional path as in renderGrid and a legend of the four levels.
void renderSafeMap(const Grid2D& geometry, const std::vector<ConfigClass>& classes,
                   const std::vector<std::array<double, 2>>& path_m, const MapRenderOptions& options,
                   const std::string& png_path);

}  // namespace rangenav::viz
