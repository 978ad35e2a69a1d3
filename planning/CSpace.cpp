#include "planning/CSpace.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "core/AtomicFile.hpp"
#include "core/Error.hpp"

namespace rangenav {

namespace {

constexpr std::int32_t kInf = std::numeric_limits<std::int32_t>::max() / 4;
constexpr int kMaxBlindCells = 200;

/// Scratch buffers of one classification, kept per thread so that repeated classifications
/// (and incremental updates) do not pay for fresh pages every time.
struct Workspace {
  std::vector<std::uint8_t> occ, unk, fr, empty_row;
  std::vector<std::int32_t> d2occ, d2unk, g;
  std::vector<std::int16_t> g16, row16;  // clamped transform: column distances, one padded row
  std::vector<std::uint16_t> geo;      // 4-connected path length from the frontier through Empty cells
  std::vector<std::int32_t> geo_src, queue;  // the frontier cell each path starts from; BFS queue
  std::vector<int> v;
  std::vector<std::int64_t> zn, zd;
  std::vector<std::int64_t> f;
  std::vector<std::int32_t> tile_start, tile_fill;
  std::vector<Eigen::Matrix<std::int16_t, 2, 1>> frontier;  // window (col, row) of each frontier cell, by tile
  // Line table: for every offset 0 <= dy <= dx with dx^2 + dy^2 <= R^2 (one octant; the others
  // are its reflections, as the supercover is) the cells (x, y) strictly between the ends, ordered
  // from both ends inwards. An eighth of the table, four bytes a cell, keeps it in the L2 cache.
  int table_radius = -1;
  int table_stride = -1;
  double table_blind2 = -1.0;
  std::vector<std::int32_t> line_start;
  std::vector<std::array<std::int16_t, 2>> line_cells;
};

Workspace& workspace() {
  thread_local Workspace ws;
  return ws;
}

/// Exact squared Euclidean distance transform (Felzenszwalb & Huttenlocher 2012, separable):
/// first the 1-D transform of the binary feature image along every column (for a binary image
/// this is the distance to the nearest feature in the column, two sweeps), then the lower
/// envelope of parabolas along every row. The envelope's intersection abscissae are kept as exact
/// fractions (numerator, 2 x column gap), so there is no rounding and no division. Cells with no
/// feature at all get kInf.
void distanceTransform(Workspace& ws, const std::vector<std::uint8_t>& feature, int w, int h,
                       std::vector<std::int32_t>& d2) {
  const std::size_t n = static_cast<std::size_t>(w) * h;
  std::vector<std::int32_t>& g = ws.g;
  g.resize(n);
  // Column pass, swept row by row (cache friendly).
  for (int c = 0; c < w; ++c) g[static_cast<std::size_t>(c)] = feature[static_cast<std::size_t>(c)] ? 0 : kInf;
  for (int r = 1; r < h; ++r) {
    const std::size_t o = static_cast<std::size_t>(r) * w;
    for (int c = 0; c < w; ++c) {
      const std::int32_t up = g[o - w + c];
      g[o + c] = feature[o + c] ? 0 : (up < kInf ? up + 1 : kInf);
    }
  }
  for (int r = h - 2; r >= 0; --r) {
    const std::size_t o = static_cast<std::size_t>(r) * w;
    for (int c = 0; c < w; ++c) {
      const std::int32_t below = g[o + w + c] + 1;
      if (below < g[o + c]) g[o + c] = below;
    }
  }
  // Row pass: lower envelope of the parabolas (q - p)^2 + g(p)^2 over the columns p with g finite.
  // Parabola k (apex v[k]) is lowest on (zn[k]/zd[k], zn[k+1]/zd[k+1]]; zd = 0 marks -infinity.
  d2.resize(n);
  std::vector<int>& v = ws.v;
  std::vector<std::int64_t>& f = ws.f;
  std::vector<std::int64_t>& zn = ws.zn;
  std::vector<std::int64_t>& zd = ws.zd;
  v.resize(static_cast<std::size_t>(w));
  f.resize(static_cast<std::size_t>(w));
  zn.resize(static_cast<std::size_t>(w) + 1);
  zd.resize(static_cast<std::size_t>(w) + 1);
  for (int r = 0; r < h; ++r) {
    const std::size_t o = static_cast<std::size_t>(r) * w;
    int k = -1;
    for (int q = 0; q < w; ++q) {
      const std::int32_t gq = g[o + q];
      if (gq >= kInf) continue;
      f[q] = static_cast<std::int64_t>(gq) * gq + static_cast<std::int64_t>(q) * q;  // f + q^2
      if (k < 0) {
        k = 0;
        v[0] = q;
        zd[0] = 0;
        continue;
      }
      std::int64_t num = 0, den = 1;
      while (true) {
        const int p = v[k];
        num = f[q] - f[p];
        den = 2 * static_cast<std::int64_t>(q - p);
        // Stop when s = num/den lies right of z[k] (always for z[0] = -infinity).
        if (zd[k] == 0 || num * zd[k] > zn[k] * den) break;
        --k;
      }
      ++k;
      v[k] = q;
      zn[k] = num;
      zd[k] = den;
    }
    if (k < 0) {
      std::fill(d2.begin() + static_cast<std::ptrdiff_t>(o), d2.begin() + static_cast<std::ptrdiff_t>(o + w), kInf);
      continue;
    }
    int j = 0;
    for (int q = 0; q < w; ++q) {
      while (j < k && zn[j + 1] < static_cast<std::int64_t>(q) * zd[j + 1]) ++j;  // z[j+1] < q
      const int p = v[j];
      const std::int64_t d = f[p] - static_cast<std::int64_t>(p) * p + static_cast<std::int64_t>(q - p) * (q - p);
      d2[o + q] = d >= kInf ? kInf : static_cast<std::int32_t>(d);
    }
  }
}

/// Largest clamp for which the windowed transform below is used (cost 2G per cell); above it the
/// exact envelope transform (linear, but branchy) is faster.
constexpr int kMaxWindowedClamp = 48;

/// Squared Euclidean distance transform clamped to G^2: d2[i] = min(exact d2, G^2), for
/// 1 <= G <= kMaxWindowedClamp. Column pass: the distance to the nearest feature in the column,
/// clamped to G (two sweeps). Row pass: d2(q) = min over |k| < G of k^2 + min(g(q + k), G)^2.
/// Exact below G^2: the nearest feature p* of a cell with d2 < G^2 has |q - p*| < G and
/// g(p*) < G, so its term is in the window and unclamped, and every other term is either an
/// exact value (>= d2) or at least G^2; at or above G^2 every term is >= G^2. Plain int16 loops
/// that the compiler vectorises (values <= 2 G^2 < 32768).
void clampedDistanceTransform(Workspace& ws, const std::vector<std::uint8_t>& feature, int w, int h, int G,
                              std::vector<std::int32_t>& d2) {
  const std::size_t n = static_cast<std::size_t>(w) * h;
  std::vector<std::int16_t>& g = ws.g16;
  g.resize(n);
  const std::int16_t gmax = static_cast<std::int16_t>(G);
  {
    const std::uint8_t* f = feature.data();
    std::int16_t* g0 = g.data();
    for (int c = 0; c < w; ++c) g0[c] = f[c] ? std::int16_t{0} : gmax;
    for (int r = 1; r < h; ++r) {
      const std::uint8_t* fr = f + static_cast<std::size_t>(r) * w;
      const std::int16_t* up = g0 + static_cast<std::size_t>(r - 1) * w;
      std::int16_t* cur = g0 + static_cast<std::size_t>(r) * w;
      for (int c = 0; c < w; ++c) {
        const std::int16_t u = static_cast<std::int16_t>(std::min<int>(up[c] + 1, G));
        cur[c] = fr[c] ? std::int16_t{0} : u;
      }
    }
    for (int r = h - 2; r >= 0; --r) {
      const std::int16_t* below = g0 + static_cast<std::size_t>(r + 1) * w;
      std::int16_t* cur = g0 + static_cast<std::size_t>(r) * w;
      for (int c = 0; c < w; ++c) cur[c] = static_cast<std::int16_t>(std::min<int>(cur[c], below[c] + 1));
    }
  }
  d2.resize(n);
  const int pad = G - 1;
  std::vector<std::int16_t>& buf = ws.row16;
  buf.assign(static_cast<std::size_t>(w + 2 * pad) * 2, static_cast<std::int16_t>(G * G));
  std::int16_t* sq = buf.data() + pad;                                   // sq[-pad .. w + pad)
  std::int16_t* out = buf.data() + static_cast<std::size_t>(w + 2 * pad);  // out[0 .. w)
  for (int r = 0; r < h; ++r) {
    const std::int16_t* gr = g.data() + static_cast<std::size_t>(r) * w;
    for (int c = 0; c < w; ++c) sq[c] = static_cast<std::int16_t>(gr[c] * gr[c]);
    for (int c = 0; c < w; ++c) out[c] = sq[c];
    for (int k = 1; k < G; ++k) {
      const std::int16_t kk = static_cast<std::int16_t>(k * k);
      const std::int16_t* lo = sq - k;
      const std::int16_t* hi = sq + k;
      for (int c = 0; c < w; ++c) {
        const std::int16_t m = static_cast<std::int16_t>(std::min(lo[c], hi[c]) + kk);
        out[c] = std::min(out[c], m);
      }
    }
    std::int32_t* dr = d2.data() + static_cast<std::size_t>(r) * w;
    for (int c = 0; c < w; ++c) dr[c] = out[c];
  }
}

/// d2 = min(exact squared distance, G^2) at least, exact below G^2: the windowed transform when
/// G is small, else the exact one (which is exact everywhere, kInf without features).
void boundedDistanceTransform(Workspace& ws, const std::vector<std::uint8_t>& feature, int w, int h, int G,
                              std::vector<std::int32_t>& d2) {
  if (G >= 1 && G <= kMaxWindowedClamp) clampedDistanceTransform(ws, feature, w, h, G, d2);
  else distanceTransform(ws, feature, w, h, d2);
}

/// Builds (or keeps) the line table for radius R [cells] (R <= kMaxBlindCells).
void buildLineTable(Workspace& ws, int R, double blind2, int stride) {
  if (ws.table_radius == R && ws.table_stride == stride && ws.table_blind2 == blind2) return;
  const int side = R + 1;
  ws.line_start.assign(static_cast<std::size_t>(side) * side + 1, 0);
  ws.line_cells.clear();
  std::vector<std::array<std::int16_t, 2>> cells;
  for (int dy = 0; dy <= R; ++dy)
    for (int dx = 0; dx <= R; ++dx) {
      const std::size_t key = static_cast<std::size_t>(dy) * side + dx;
      ws.line_start[key] = static_cast<std::int32_t>(ws.line_cells.size());
      if (dy > dx || static_cast<double>(dx * dx + dy * dy) > blind2) continue;
      cells.clear();
      forEachLineCell(Eigen::Vector2i(0, 0), Eigen::Vector2i(dx, dy), [&](int x, int y) {
        if ((x || y) && (x != dx || y != dy)) cells.push_back({static_cast<std::int16_t>(x), static_cast<std::int16_t>(y)});
        return true;
      });
      // From both ends inwards: a blocker near either end is found early.
      for (std::size_t lo = 0, hi = cells.size(); lo < hi;) {
        ws.line_cells.push_back(cells[lo++]);
        if (lo < hi) ws.line_cells.push_back(cells[--hi]);
      }
    }
  ws.line_start.back() = static_cast<std::int32_t>(ws.line_cells.size());
  ws.table_radius = R;
  ws.table_stride = stride;
  ws.table_blind2 = blind2;
}

void validate(const CSpaceConfig& c, double res) {
  if (!(c.robot_radius_m > 0.0) || !std::isfinite(c.robot_radius_m))
    throw ConfigError("CSpace: robot_radius_m must be positive, got " + std::to_string(c.robot_radius_m));
  if (!(c.blind_radius_m >= 0.0) || !std::isfinite(c.blind_radius_m))
    throw ConfigError("CSpace: blind_radius_m must be >= 0, got " + std::to_string(c.blind_radius_m));
  if (!(c.clearance_cap_m >= c.robot_radius_m) || !std::isfinite(c.clearance_cap_m))
    throw ConfigError("CSpace: clearance_cap_m must be finite and >= robot_radius_m, got " +
                      std::to_string(c.clearance_cap_m));
  // The visibility line table holds every offset within R_blind: bound its size.
  if (c.blind_radius_m / res > kMaxBlindCells || c.clearance_cap_m / res > kMaxBlindCells)
    throw ConfigError("CSpace: blind_radius_m and clearance_cap_m may span at most " + std::to_string(kMaxBlindCells) +
                      " cells, got " + std::to_string(c.blind_radius_m / res) + " and " +
                      std::to_string(c.clearance_cap_m / res) + " cells");
}

/// Radii in cells and the window margin.
struct Radii {
  double rho2;   ///< squared robot radius [cells^2], lowered by an epsilon (strict "<" test)
  double blind2; ///< squared R_blind [cells^2], raised by an epsilon ("<=" test)
  double cap;    ///< clearance cap [cells]
  int blind;     ///< ceil(R_blind) [cells]
  int margin;    ///< window margin [cells]
  int clamp_occ; ///< distances to Occupied are needed exactly below clamp_occ^2 (>= cap, rho) [cells]
  int clamp_unk; ///< distances to Unknown are needed exactly below clamp_unk^2 (>= rho) [cells]
};

Radii radiiOf(const CSpaceConfig& c, double res) {
  Radii r{};
  const double rho = c.robot_radius_m / res, blind = c.blind_radius_m / res;
  r.rho2 = rho * rho - 1e-9;
  r.blind2 = blind * blind + 1e-9;
  r.cap = c.clearance_cap_m / res;
  r.blind = static_cast<int>(std::ceil(blind));
  r.margin = std::max({r.blind + 1, static_cast<int>(std::ceil(rho)), static_cast<int>(std::ceil(r.cap))}) + 1;
  // +1: margin against rounding; any clamp >= the needed radius gives the same classification.
  r.clamp_unk = static_cast<int>(std::ceil(rho)) + 1;
  r.clamp_occ = std::max(static_cast<int>(std::ceil(r.cap)), r.clamp_unk);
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
  Workspace& ws = workspace();
  const Radii rad = radiiOf(cs.config, grid.resolution_m);
  const CellBox win = clip(grow(area, rad.margin), grid.width, grid.height);
  const int ww = win.col_max - win.col_min + 1, wh = win.row_max - win.row_min + 1;
  const std::size_t wn = static_cast<std::size_t>(ww) * wh;
  const Cell* cells = grid.cells.data();
  const int gw = grid.width;

  // Feature images over the window. Frontier: Unknown with an Empty 8-neighbour, i.e. Unknown and
  // inside the 3 x 3 dilation of the Empty cells (computed separably; rows beyond the window are
  // read from the grid).
  ws.occ.resize(wn);
  ws.unk.resize(wn);
  ws.fr.resize(wn);
  auto dilatedEmptyRow = [&](int gy, std::uint8_t* out) {  // out[c] for window columns
    if (gy < 0 || gy >= grid.height) {
      std::fill(out, out + ww, std::uint8_t{0});
      return;
    }
    const Cell* row = cells + static_cast<std::size_t>(gy) * gw;
    for (int c = 0; c < ww; ++c) {
      const int x = win.col_min + c;
      out[c] = (row[x] == Cell::Empty) | (x > 0 && row[x - 1] == Cell::Empty) | (x + 1 < gw && row[x + 1] == Cell::Empty);
    }
  };
  ws.empty_row.resize(static_cast<std::size_t>(ww) * 3);
  std::uint8_t* rows3[3] = {ws.empty_row.data(), ws.empty_row.data() + ww, ws.empty_row.data() + 2 * ww};
  dilatedEmptyRow(win.row_min - 1, rows3[0]);
  dilatedEmptyRow(win.row_min, rows3[1]);
  for (int r = 0; r < wh; ++r) {
    const int gy = win.row_min + r;
    dilatedEmptyRow(gy + 1, rows3[2]);
    const Cell* row = cells + static_cast<std::size_t>(gy) * gw + win.col_min;
    const std::size_t o = static_cast<std::size_t>(r) * ww;
    for (int c = 0; c < ww; ++c) {
      const Cell cell = row[c];
      ws.occ[o + c] = cell == Cell::Occupied;
      const bool u = cell == Cell::Unknown;
      ws.unk[o + c] = u;
      ws.fr[o + c] = u & (rows3[0][c] | rows3[1][c] | rows3[2][c]);
    }
    std::uint8_t* t = rows3[0];
    rows3[0] = rows3[1];
    rows3[1] = rows3[2];
    rows3[2] = t;
  }
  // The consumers below only need d2occ exactly below max(cap, rho)^2 (clearance, plannable) and
  // d2unk exactly below rho^2 (overlap): clamped transforms give identical results.
  boundedDistanceTransform(ws, ws.occ, ww, wh, rad.clamp_occ, ws.d2occ);
  boundedDistanceTransform(ws, ws.unk, ww, wh, rad.clamp_unk, ws.d2unk);
  const std::vector<std::int32_t>& d2occ = ws.d2occ;
  const std::vector<std::int32_t>& d2unk = ws.d2unk;

  // Pruning bound. A directly visible frontier cell F is joined to the robot cell C by its
  // supercover: a 4-connected chain of Empty cells of exactly |dx| + |dy| steps (at a lattice
  // corner both side cells belong to it). So the 4-connected path length `geo` from the frontier
  // through Empty cells satisfies geo(C) <= |dx| + |dy| <= sqrt(2) R_blind for every F that C
  // sees, and a frontier cell nearer than geo(C) in |dx| + |dy| cannot be seen. The chain lies in
  // the bounding box of C and F, inside the window, so a search confined to the window gives a
  // geo(C) that is still <= |dx| + |dy| for every visible F: pruning never changes the answer.
  const int geo_max = static_cast<int>(std::floor(std::sqrt(2.0 * rad.blind2)));
  constexpr std::uint16_t kFar = 0xFFFF;
  ws.geo.assign(wn, kFar);
  ws.geo_src.resize(wn);
  ws.queue.clear();
  for (std::size_t wi = 0; wi < wn; ++wi)
    if (ws.fr[wi]) {
      ws.geo[wi] = 0;
      ws.geo_src[wi] = static_cast<std::int32_t>(wi);
      ws.queue.push_back(static_cast<std::int32_t>(wi));
    }
  for (std::size_t head = 0; head < ws.queue.size(); ++head) {
    const std::int32_t a = ws.queue[head];
    const int d = ws.geo[static_cast<std::size_t>(a)] + 1;
    if (d > geo_max) break;  // FIFO: every later entry is at least as far
    const int ar = a / ww, ac = a - ar * ww;
    const std::int32_t nbr[4] = {ac > 0 ? a - 1 : -1, ac + 1 < ww ? a + 1 : -1, ar > 0 ? a - ww : -1,
                                 ar + 1 < wh ? a + ww : -1};
    for (const std::int32_t b : nbr) {
      if (b < 0 || ws.geo[static_cast<std::size_t>(b)] != kFar) continue;
      if (ws.occ[static_cast<std::size_t>(b)] | ws.unk[static_cast<std::size_t>(b)]) continue;  // Empty cells only
      ws.geo[static_cast<std::size_t>(b)] = static_cast<std::uint16_t>(d);
      ws.geo_src[static_cast<std::size_t>(b)] = ws.geo_src[static_cast<std::size_t>(a)];
      ws.queue.push_back(b);
    }
  }

  // Frontier cells bucketed in 16 x 16 tiles (CSR) for the disc queries.
  constexpr int T = 16;
  const int tx_n = (ww + T - 1) / T, ty_n = (wh + T - 1) / T;
  ws.tile_start.assign(static_cast<std::size_t>(tx_n) * ty_n + 1, 0);
  for (int r = 0; r < wh; ++r)
    for (int c = 0; c < ww; ++c)
      if (ws.fr[static_cast<std::size_t>(r) * ww + c]) ++ws.tile_start[static_cast<std::size_t>(r / T) * tx_n + c / T + 1];
  for (std::size_t t = 1; t < ws.tile_start.size(); ++t) ws.tile_start[t] += ws.tile_start[t - 1];
  ws.tile_fill.assign(ws.tile_start.begin(), ws.tile_start.end() - 1);
  ws.frontier.resize(static_cast<std::size_t>(ws.tile_start.back()));
  for (int r = 0; r < wh; ++r)
    for (int c = 0; c < ww; ++c) {
      const std::size_t wi = static_cast<std::size_t>(r) * ww + c;
      if (ws.fr[wi])
        ws.frontier[static_cast<std::size_t>(ws.tile_fill[static_cast<std::size_t>(r / T) * tx_n + c / T]++)] =
            Eigen::Matrix<std::int16_t, 2, 1>(static_cast<std::int16_t>(c), static_cast<std::int16_t>(r));
    }

  const int R = rad.blind;
  buildLineTable(ws, R, rad.blind2, gw);
  const int side = R + 1;
  const std::int32_t* line_start = ws.line_start.data();
  const std::array<std::int16_t, 2>* line_cells = ws.line_cells.data();
  const std::ptrdiff_t gstride = gw;
  // Is the cell at grid index `base` able to see the cell (dx, dy) away directly? The octant
  // entry of (|dx|, |dy|) (swapped when |dy| > |dx|) mapped back: a stored (x, y) is x steps along
  // ux and y along uy.
  auto sees = [&](std::size_t base, int dx, int dy) {
    const int ax = dx < 0 ? -dx : dx, ay = dy < 0 ? -dy : dy;
    const std::ptrdiff_t sx = dx < 0 ? -1 : 1, sy = dy < 0 ? -gstride : gstride;
    const bool swap = ay > ax;
    const std::ptrdiff_t ux = swap ? sy : sx, uy = swap ? sx : sy;
    const std::size_t key = swap ? static_cast<std::size_t>(ax) * side + ay : static_cast<std::size_t>(ay) * side + ax;
    const Cell* b = cells + base;
    for (std::int32_t k = line_start[key]; k < line_start[key + 1]; ++k)
      if (b[line_cells[k][0] * ux + line_cells[k][1] * uy] != Cell::Empty) return false;
    return true;
  };
  // Is any frontier cell within R_blind of window cell (c, r) directly visible?
  Eigen::Vector2i last_seen(0, 0);  // window cell a cell of row last_seen_row saw
  int last_seen_row = -1;
  auto seesFrontier = [&](std::size_t base, int c, int r, std::size_t wi) {
    // The frontier cell the shortest path comes from first: most cells near a frontier see it.
    const int g0 = ws.geo[wi];
    const std::int32_t nf = ws.geo_src[wi];
    const int nfr = nf / ww, nfc = nf - nfr * ww;
    {
      const int ex = nfc - c, ey = nfr - r;
      if (static_cast<double>(ex * ex + ey * ey) <= rad.blind2 && sees(base, ex, ey)) {
        last_seen = Eigen::Vector2i(nfc, nfr);
        last_seen_row = r;
        return true;
      }
    }
    // Then the one the previous cell of the row saw.
    if (last_seen_row == r && (last_seen.x() != nfc || last_seen.y() != nfr)) {
      const int ex = last_seen.x() - c, ey = last_seen.y() - r;
      if (static_cast<double>(ex * ex + ey * ey) <= rad.blind2 && sees(base, ex, ey)) return true;
    }
    const int tx0 = std::max(0, (c - R) / T), tx1 = std::min(tx_n - 1, (c + R) / T);
    const int ty0 = std::max(0, (r - R) / T), ty1 = std::min(ty_n - 1, (r + R) / T);
    for (int ty = ty0; ty <= ty1; ++ty) {
      const int y0 = ty * T, y1 = y0 + T - 1;
      const int ddy = std::max({0, y0 - r, r - y1});
      for (int tx = tx0; tx <= tx1; ++tx) {
        const std::size_t t = static_cast<std::size_t>(ty) * tx_n + tx;
        if (ws.tile_start[t] == ws.tile_start[t + 1]) continue;
        const int x0 = tx * T, x1 = x0 + T - 1;
        const int ddx = std::max({0, x0 - c, c - x1});
        if (static_cast<double>(ddx * ddx + ddy * ddy) > rad.blind2) continue;
        for (std::int32_t k = ws.tile_start[t]; k < ws.tile_start[t + 1]; ++k) {
          const auto& f = ws.frontier[static_cast<std::size_t>(k)];
          const int ex = f.x() - c, ey = f.y() - r;
          if (std::abs(ex) + std::abs(ey) < g0) continue;  // cannot be seen (see geo above)
          if (static_cast<double>(ex * ex + ey * ey) > rad.blind2) continue;
          if (sees(base, ex, ey)) {
            last_seen = Eigen::Vector2i(f.x(), f.y());
            last_seen_row = r;
            return true;
          }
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
      const Cell cell = cells[gi];
      const double d2o = static_cast<double>(d2occ[wi]);
      cs.clearance_m[gi] = d2o >= rad.cap * rad.cap ? static_cast<float>(rad.cap) * res
                                                      : static_cast<float>(std::sqrt(d2o)) * res;
      const bool plannable = cell != Cell::Occupied && d2o >= rad.rho2;
      const bool overlap = cell == Cell::Unknown || static_cast<double>(d2unk[wi]) < rad.rho2;
      cs.plannable[gi] = plannable;
      cs.overlaps_unknown[gi] = overlap;
      ConfigClass k;
      if (cell == Cell::Unknown) k = ConfigClass::Unknown;
      else if (!plannable || overlap) k = ConfigClass::Collision;
      else if (ws.geo[wi] > geo_max) k = ConfigClass::VisionSafe;
      else k = seesFrontier(gi, c, r, wi) ? ConfigClass::PhysicalSafe : ConfigClass::VisionSafe;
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
  if (grid.width <= 0 || grid.height <= 0 || grid.cells.size() != static_cast<std::size_t>(grid.width) * grid.height)
    throw ConfigError("CSpace: the grid is empty or its cell count disagrees with width x height");
  if (grid.width > 32767 || grid.height > 32767) throw ConfigError("CSpace: grid wider or taller than 32767 cells");
  if (!(grid.resolution_m > 0.0)) throw ConfigError("CSpace: grid resolution_m must be positive");
  validate(config, grid.resolution_m);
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

std::array<std::uint8_t, 3> safeMapColour(ConfigClass c) {
  switch (c) {
    case ConfigClass::Collision: return {200, 30, 30};
    case ConfigClass::PhysicalSafe: return {230, 200, 40};
    case ConfigClass::VisionSafe: return {40, 170, 60};
    case ConfigClass::Unknown: break;
  }
  return {128, 128, 128};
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
        const auto col = safeMapColour(cs.at(c, row));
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
