#include "planning/CSpace.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/AtomicFile.hpp"
#include "core/Error.hpp"

namespace rangenav {

namespace {

constexpr std::int32_t kInf = std::numeric_limits<std::int32_t>::max() / 4;

/// Exact squared Euclidean distance transform (Felzenszwalb & Huttenlocher 2012, separable):
/// first the 1-D transform of the binary feature image along every column (for a binary image
/// this is the distance to the nearest feature in the column, two sweeps), then the lower
/// envelope of parabolas along every row. `nearest` (optional) receives the index of a nearest
/// feature. Cells with no feature at all get kInf.
void distanceTransform(const std::vector<std::uint8_t>& feature, int w, int h, std::vector<std::int32_t>& d2,
                       std::vector<std::int32_t>* nearest) {
  const std::size_t n = static_cast<std::size_t>(w) * h;
  std::vector<std::int32_t> g(n);
  std::vector<std::int32_t> grow;  // row of the nearest feature in the column
  if (nearest) grow.resize(n);
  // Column pass, swept row by row (cache friendly).
  for (int r = 0; r < h; ++r) {
    const std::size_t o = static_cast<std::size_t>(r) * w;
    for (int c = 0; c < w; ++c) {
      if (feature[o + c]) {
        g[o + c] = 0;
        if (nearest) grow[o + c] = r;
      } else if (r > 0 && g[o - w + c] < kInf) {
        g[o + c] = g[o - w + c] + 1;
        if (nearest) grow[o + c] = grow[o - w + c];
      } else {
        g[o + c] = kInf;
      }
    }
  }
  for (int r = h - 2; r >= 0; --r) {
    const std::size_t o = static_cast<std::size_t>(r) * w;
    for (int c = 0; c < w; ++c) {
      const std::int32_t below = g[o + w + c];
      if (below < kInf && below + 1 < g[o + c]) {
        g[o + c] = below + 1;
        if (nearest) grow[o + c] = grow[o + w + c];
      }
    }
  }
  // Row pass: lower envelope of the parabolas (q - v)^2 + g(v)^2 over the columns v with g finite.
  d2.assign(n, kInf);
  if (nearest) nearest->assign(n, -1);
  std::vector<int> v(static_cast<std::size_t>(w));
  std::vector<double> z(static_cast<std::size_t>(w) + 1);
  std::vector<std::int64_t> f(static_cast<std::size_t>(w));
  for (int r = 0; r < h; ++r) {
    const std::size_t o = static_cast<std::size_t>(r) * w;
    int k = -1;
    for (int q = 0; q < w; ++q) {
      const std::int32_t gq = g[o + q];
      if (gq >= kInf) continue;
      f[q] = static_cast<std::int64_t>(gq) * gq;
      if (k < 0) {
        k = 0;
        v[0] = q;
        z[0] = -std::numeric_limits<double>::infinity();
        z[1] = std::numeric_limits<double>::infinity();
        continue;
      }
      double s = 0.0;
      while (true) {  // z[0] = -inf stops the loop at k = 0
        const int p = v[k];
        s = static_cast<double>((f[q] + static_cast<std::int64_t>(q) * q) - (f[p] + static_cast<std::int64_t>(p) * p)) /
            (2.0 * (q - p));
        if (s > z[k]) break;
        --k;
      }
      ++k;
      v[k] = q;
      z[k] = s;
      z[k + 1] = std::numeric_limits<double>::infinity();
    }
    if (k < 0) continue;
    int j = 0;
    for (int q = 0; q < w; ++q) {
      while (z[j + 1] < q) ++j;
      const int p = v[j];
      const std::int64_t d = static_cast<std::int64_t>(q - p) * (q - p) + f[p];
      d2[o + q] = d >= kInf ? kInf : static_cast<std::int32_t>(d);
      if (nearest) (*nearest)[o + q] = grow[o + p] * w + p;
    }
  }
}

void validate(const CSpaceConfig& c) {
  if (!(c.robot_radius_m > 0.0) || !std::isfinite(c.robot_radius_m))
    throw ConfigError("CSpace: robot_radius_m must be positive, got " + std::to_string(c.robot_radius_m));
  if (!(c.blind_radius_m >= 0.0) || !std::isfinite(c.blind_radius_m))
    throw ConfigError("CSpace: blind_radius_m must be >= 0, got " + std::to_string(c.blind_radius_m));
  if (!(c.clearance_cap_m >= c.robot_radius_m) || !std::isfinite(c.clearance_cap_m))
    throw ConfigError("CSpace: clearance_cap_m must be finite and >= robot_radius_m, got " +
                      std::to_string(c.clearance_cap_m));
}

/// Radii in cells and the window margin.
struct Radii {
  double rho2;   ///< squared robot radius [cells^2], lowered by an epsilon (strict "<" test)
  double blind2; ///< squared R_blind [cells^2], raised by an epsilon ("<=" test)
  double cap;    ///< clearance cap [cells]
  int blind;     ///< ceil(R_blind) [cells]
  int margin;    ///< window margin [cells]
};

Radii radiiOf(const CSpaceConfig& c, double res) {
  Radii r{};
  const double rho = c.robot_radius_m / res, blind = c.blind_radius_m / res;
  r.rho2 = rho * rho - 1e-9;
  r.blind2 = blind * blind + 1e-9;
  r.cap = c.clearance_cap_m / res;
  r.blind = static_cast<int>(std::ceil(blind));
  r.margin = std::max({r.blind + 1, static_cast<int>(std::ceil(rho)), static_cast<int>(std::ceil(r.cap))}) + 1;
  return r;
}

CellBox clip(CellBox b, int w, int h) {
  b.col_min = std::max(b.col_min, 0);
  b.row_min = std::max(b.row_min, 0);
  b.col_max = std::min(b.col_max, w - 1);
  b.row_max = std::min(b.row_max, h - 1);
  return b;
}

CellBox grow(const CellBox& b, int m) { return {b.col_min - m, b.row_min - m, b.col_max + m, b.row_max + m}; }

inline bool visibleFast(const Grid2D& grid, int ax, int ay, int bx, int by) {
  const Cell* cells = grid.cells.data();
  const int w = grid.width;
  return forEachLineCell(Eigen::Vector2i(ax, ay), Eigen::Vector2i(bx, by), [&](int x, int y) {
    if ((x == ax && y == ay) || (x == bx && y == by)) return true;
    return cells[static_cast<std::size_t>(y) * w + x] == Cell::Empty;
  });
}

/// Classifies the cells in `area` (clipped, non-empty) reading the grid within area + margin.
void classifyWindow(const Grid2D& grid, CSpace& cs, const CellBox& area) {
  const Radii rad = radiiOf(cs.config, grid.resolution_m);
  const CellBox win = clip(grow(area, rad.margin), grid.width, grid.height);
  const int ww = win.col_max - win.col_min + 1, wh = win.row_max - win.row_min + 1;
  const std::size_t wn = static_cast<std::size_t>(ww) * wh;

  // Feature images over the window.
  std::vector<std::uint8_t> occ(wn), unk(wn), fr(wn);
  for (int r = 0; r < wh; ++r) {
    const int gy = win.row_min + r;
    for (int c = 0; c < ww; ++c) {
      const int gx = win.col_min + c;
      const Cell cell = grid.cells[grid.index(gx, gy)];
      const std::size_t wi = static_cast<std::size_t>(r) * ww + c;
      occ[wi] = cell == Cell::Occupied;
      unk[wi] = cell == Cell::Unknown;
      if (cell == Cell::Unknown) {
        bool frontier = false;
        for (int dy = -1; dy <= 1 && !frontier; ++dy)
          for (int dx = -1; dx <= 1 && !frontier; ++dx)
            if ((dx || dy) && grid.inside(gx + dx, gy + dy) && grid.at(gx + dx, gy + dy) == Cell::Empty) frontier = true;
        fr[wi] = frontier;
      }
    }
  }
  std::vector<std::int32_t> d2occ, d2unk, d2fr, nearfr;
  distanceTransform(occ, ww, wh, d2occ, nullptr);
  distanceTransform(unk, ww, wh, d2unk, nullptr);
  distanceTransform(fr, ww, wh, d2fr, &nearfr);

  // Frontier cells bucketed in 8 x 8 tiles (CSR) for the disc queries.
  constexpr int T = 8;
  const int tx_n = (ww + T - 1) / T, ty_n = (wh + T - 1) / T;
  std::vector<std::int32_t> tile_start(static_cast<std::size_t>(tx_n) * ty_n + 1, 0);
  for (std::size_t wi = 0; wi < wn; ++wi)
    if (fr[wi]) ++tile_start[static_cast<std::size_t>((wi / ww) / T) * tx_n + (wi % ww) / T + 1];
  for (std::size_t t = 1; t < tile_start.size(); ++t) tile_start[t] += tile_start[t - 1];
  std::vector<std::int32_t> tile_fill(tile_start.begin(), tile_start.end() - 1);
  std::vector<Eigen::Matrix<std::int16_t, 2, 1>> frontier(static_cast<std::size_t>(tile_start.back()));
  for (std::size_t wi = 0; wi < wn; ++wi)
    if (fr[wi]) {
      const int c = static_cast<int>(wi % ww), r = static_cast<int>(wi / ww);
      frontier[static_cast<std::size_t>(tile_fill[static_cast<std::size_t>(r / T) * tx_n + c / T]++)] =
          Eigen::Matrix<std::int16_t, 2, 1>(static_cast<std::int16_t>(c), static_cast<std::int16_t>(r));
    }

  // Is any frontier cell within R_blind of window cell (c, r) directly visible?
  auto seesFrontier = [&](int c, int r, std::size_t wi) {
    const int gx = win.col_min + c, gy = win.row_min + r;
    // The nearest frontier cell first: most cells near a frontier see it.
    const int nf = nearfr[wi];
    if (visibleFast(grid, gx, gy, win.col_min + nf % ww, win.row_min + nf / ww)) return true;
    const int R = rad.blind;
    const int tx0 = std::max(0, (c - R) / T), tx1 = std::min(tx_n - 1, (c + R) / T);
    const int ty0 = std::max(0, (r - R) / T), ty1 = std::min(ty_n - 1, (r + R) / T);
    for (int ty = ty0; ty <= ty1; ++ty) {
      const int y0 = ty * T, y1 = y0 + T - 1;
      const int ddy = std::max({0, y0 - r, r - y1});
      for (int tx = tx0; tx <= tx1; ++tx) {
        const std::size_t t = static_cast<std::size_t>(ty) * tx_n + tx;
        if (tile_start[t] == tile_start[t + 1]) continue;
        const int x0 = tx * T, x1 = x0 + T - 1;
        const int ddx = std::max({0, x0 - c, c - x1});
        if (static_cast<double>(ddx * ddx + ddy * ddy) > rad.blind2) continue;
        for (std::int32_t k = tile_start[t]; k < tile_start[t + 1]; ++k) {
          const int fc = frontier[static_cast<std::size_t>(k)].x(), frr = frontier[static_cast<std::size_t>(k)].y();
          const int ex = fc - c, ey = frr - r;
          if (static_cast<double>(ex * ex + ey * ey) > rad.blind2) continue;
          if (fc == nf % ww && frr == nf / ww) continue;  // tested above
          if (visibleFast(grid, gx, gy, win.col_min + fc, win.row_min + frr)) return true;
        }
      }
    }
    return false;
  };

  const float res = static_cast<float>(grid.resolution_m);
  for (int gy = area.row_min; gy <= area.row_max; ++gy) {
    const int r = gy - win.row_min;
    for (int gx = area.col_min; gx <= area.col_max; ++gx) {
      const int c = gx - win.col_min;
      const std::size_t wi = static_cast<std::size_t>(r) * ww + c;
      const std::size_t gi = grid.index(gx, gy);
      const Cell cell = grid.cells[gi];
      const double d_occ = std::sqrt(static_cast<double>(d2occ[wi]));
      cs.clearance_m[gi] = static_cast<float>(std::min(d_occ, rad.cap)) * res;
      const bool plannable = cell != Cell::Occupied && static_cast<double>(d2occ[wi]) >= rad.rho2;
      const bool overlap = cell == Cell::Unknown || static_cast<double>(d2unk[wi]) < rad.rho2;
      cs.plannable[gi] = plannable;
      cs.overlaps_unknown[gi] = overlap;
      ConfigClass k;
      if (cell == Cell::Unknown) k = ConfigClass::Unknown;
      else if (!plannable || overlap) k = ConfigClass::Collision;
      else if (static_cast<double>(d2fr[wi]) > rad.blind2) k = ConfigClass::VisionSafe;
      else k = seesFrontier(c, r, wi) ? ConfigClass::PhysicalSafe : ConfigClass::VisionSafe;
      cs.classes[gi] = k;
    }
  }
}

}  // namespace

const char* toString(ConfigClass c) {
  switch (c) {
    case ConfigClass::Collision: return "collision";
    case ConfigClass::PhysicalSafe: return "physical_safe";
    case ConfigClass::VisionSafe: return "vision_safe";
    case ConfigClass::Unknown: return "unknown";
  }
  return "?";
}

CSpace classifyCSpace(const Grid2D& grid, const CSpaceConfig& config) {
  validate(config);
  if (grid.width <= 0 || grid.height <= 0 || grid.cells.size() != static_cast<std::size_t>(grid.width) * grid.height)
    throw ConfigError("CSpace: the grid is empty or its cell count disagrees with width x height");
  if (grid.width > 32767 || grid.height > 32767) throw ConfigError("CSpace: grid wider or taller than 32767 cells");
  if (!(grid.resolution_m > 0.0)) throw ConfigError("CSpace: grid resolution_m must be positive");
  CSpace cs;
  cs.config = config;
  cs.width = grid.width;
  cs.height = grid.height;
  cs.resolution_m = grid.resolution_m;
  cs.origin_m = grid.origin_m;
  const std::size_t n = grid.cells.size();
  cs.classes.assign(n, ConfigClass::Unknown);
  cs.clearance_m.assign(n, 0.0f);
  cs.overlaps_unknown.assign(n, 0);
  cs.plannable.assign(n, 0);
  classifyWindow(grid, cs, CellBox{0, 0, grid.width - 1, grid.height - 1});
  return cs;
}

CellBox affectedBox(const CSpace& cspace, const CellBox& changed) {
  const Radii rad = radiiOf(cspace.config, cspace.resolution_m);
  return clip(grow(changed, rad.margin), cspace.width, cspace.height);
}

void updateCSpace(CSpace& cspace, const Grid2D& grid, const CellBox& changed) {
  if (grid.width != cspace.width || grid.height != cspace.height || grid.resolution_m != cspace.resolution_m)
    throw InputError("updateCSpace: the grid's size or resolution differs from the classified one");
  if (grid.cells.size() != static_cast<std::size_t>(grid.width) * grid.height)
    throw InputError("updateCSpace: the grid's cell count disagrees with width x height");
  const CellBox box = clip(changed, grid.width, grid.height);
  if (box.empty()) return;
  classifyWindow(grid, cspace, affectedBox(cspace, box));
}

void updateCSpace(CSpace& cspace, const Grid2D& grid, const std::vector<Eigen::Vector2i>& changed) {
  if (changed.empty()) return;
  CellBox b{changed.front().x(), changed.front().y(), changed.front().x(), changed.front().y()};
  for (const auto& p : changed) {
    b.col_min = std::min(b.col_min, p.x());
    b.row_min = std::min(b.row_min, p.y());
    b.col_max = std::max(b.col_max, p.x());
    b.row_max = std::max(b.row_max, p.y());
  }
  updateCSpace(cspace, grid, b);
}

bool directlyVisible(const Grid2D& grid, Eigen::Vector2i from, Eigen::Vector2i to) {
  if (!grid.inside(from.x(), from.y()) || !grid.inside(to.x(), to.y()))
    throw InputError("directlyVisible: cell outside the grid");
  return visibleFast(grid, from.x(), from.y(), to.x(), to.y());
}

std::uint8_t safeMapGrey(ConfigClass c) {
  switch (c) {
    case ConfigClass::Collision: return 0;
    case ConfigClass::Unknown: return 96;
    case ConfigClass::PhysicalSafe: return 176;
    case ConfigClass::VisionSafe: return 255;
  }
  return 0;
}

PgmImage safeMapImage(const CSpace& cs) {
  PgmImage img;
  img.width = cs.width;
  img.height = cs.height;
  img.pixels.resize(cs.classes.size());
  for (int row = 0; row < cs.height; ++row)
    for (int c = 0; c < cs.width; ++c)
      img.pixels[static_cast<std::size_t>(cs.height - 1 - row) * cs.width + c] = safeMapGrey(cs.at(c, row));
  return img;
}

void writeSafeMap(const std::string& path, const CSpace& cs) {
  auto endsWith = [&](const char* ext) {
    const std::string e(ext);
    return path.size() >= e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0;
  };
  if (endsWith(".pgm")) {
    writeFileAtomically(path, encodePgm(safeMapImage(cs)));
  } else if (endsWith(".ppm")) {
    std::vector<std::uint8_t> rgb(cs.classes.size() * 3);
    for (int row = 0; row < cs.height; ++row)
      for (int c = 0; c < cs.width; ++c) {
        static const std::uint8_t colours[4][3] = {{200, 30, 30}, {230, 200, 40}, {40, 170, 60}, {128, 128, 128}};
        const auto* col = colours[static_cast<int>(cs.at(c, row))];
        const std::size_t o = (static_cast<std::size_t>(cs.height - 1 - row) * cs.width + c) * 3;
        rgb[o] = col[0];
        rgb[o + 1] = col[1];
        rgb[o + 2] = col[2];
      }
    writeFileAtomically(path, encodePpm(cs.width, cs.height, rgb));
  } else {
    throw InputError(path + ": safe map file name must end in .pgm or .ppm");
  }
}

}  // namespace rangenav
