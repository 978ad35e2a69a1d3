#include "planning/CSpace.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define RANGENAV_CSPACE_X86 1
#endif

#include "core/AtomicFile.hpp"
#include "core/Error.hpp"

namespace rangenav {

namespace {

constexpr std::int32_t kInf = std::numeric_limits<std::int32_t>::max() / 4;
constexpr int kMaxBlindCells = 200;

/// One run of a line's cells along its major axis, in the canonical octant 0 <= dy <= dx: the
/// cells (major0 .. end - 1, minor). len = end - major0 <= 56, so one unaligned 64-bit load holds
/// it (read as one little-endian 32-bit word: minor, major0, end, len from the low byte up).
struct LineRun {
  std::uint8_t minor, major0, end, len;  // end = major0 + len
};
constexpr int kMaxRun = 56;

/// Scratch buffers of one classification, kept per thread so that repeated classifications
/// (and incremental updates) do not pay for fresh pages every time.
struct Workspace {
  std::vector<std::uint8_t> occ, unk, fr, empty_row, g8, need, open;
  std::vector<std::int32_t> d2occ, d2unk, g;
  std::vector<std::int16_t> g16, row16;  // clamped transform: column distances, one padded row
  std::vector<std::uint16_t> geo;      // 4-connected path length from the frontier through Empty cells (padded window)
  std::vector<std::int32_t> geo_src, queue;  // the frontier cell (index in `frontier`) each path starts from; BFS queue
  std::vector<int> v;
  std::vector<std::int64_t> zn, zd;
  std::vector<std::int64_t> f;
  std::vector<std::int32_t> tile_start, tile_fill;
  std::vector<std::int16_t> frontier;  // window (col, row) pairs of the frontier cells, by tile, padded
  // Non-Empty cells of the window as bits: row-major (bit c of row r) and column-major (bit r of
  // row c), so that the cells of a line are a few runs of bits along its major axis.
  std::vector<std::uint8_t> row_bits, col_bits;
  std::vector<std::array<std::int16_t, 2>> last_blocker;  // per frontier cell: what blocked its last line
  // Line table: for every offset 0 <= dy <= dx with dx^2 + dy^2 <= R^2 (one octant; the others
  // are its reflections, as the supercover is) the cells strictly between the ends as runs along
  // the major axis, ordered from the far end back.
  int table_radius = -1;
  double table_blind2 = -1.0;
  std::vector<std::int32_t> line_start;
  std::vector<LineRun> line_runs;
  // Clearance [m] of the squared distances 0 .. size - 1 [cells^2] for the cap and resolution below.
  std::vector<float> clearance_of_d2;
  double clearance_cap = -1.0, clearance_res = -1.0;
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
/// The body is inlined twice: into the baseline function and into an AVX2 one (run-time dispatch).
__attribute__((always_inline)) inline void clampedDistanceTransformBody(Workspace& ws, const std::vector<std::uint8_t>& feature,
                                                                        int w, int h, int G, const CellBox& out,
                                                                        std::vector<std::int32_t>& d2) {
  const std::size_t n = static_cast<std::size_t>(w) * h;
  std::vector<std::int16_t>& g = ws.g16;
  g.resize(n);
  const std::int16_t gmax = static_cast<std::int16_t>(G);
  const int pad = G - 1;
  // Only the columns within pad of the output box matter to it (the others are G^2 below).
  const int gc0 = std::max(0, out.col_min - pad), gc1 = std::min(w - 1, out.col_max + pad), gn = gc1 - gc0 + 1;
  {
    const std::uint8_t* f = feature.data() + gc0;
    std::int16_t* g0 = g.data() + gc0;
    for (int c = 0; c < gn; ++c) g0[c] = f[c] ? std::int16_t{0} : gmax;
    for (int r = 1; r < h; ++r) {
      const std::uint8_t* fr = f + static_cast<std::size_t>(r) * w;
      const std::int16_t* up = g0 + static_cast<std::size_t>(r - 1) * w;
      std::int16_t* cur = g0 + static_cast<std::size_t>(r) * w;
      for (int c = 0; c < gn; ++c) {
        const std::int16_t u = static_cast<std::int16_t>(std::min<int>(up[c] + 1, G));
        cur[c] = fr[c] ? std::int16_t{0} : u;
      }
    }
    for (int r = h - 2; r >= 0; --r) {
      const std::int16_t* below = g0 + static_cast<std::size_t>(r + 1) * w;
      std::int16_t* cur = g0 + static_cast<std::size_t>(r) * w;
      for (int c = 0; c < gn; ++c) cur[c] = static_cast<std::int16_t>(std::min<int>(cur[c], below[c] + 1));
    }
  }
  d2.resize(n);
  std::vector<std::int16_t>& buf = ws.row16;
  buf.assign(static_cast<std::size_t>(w + 2 * pad), static_cast<std::int16_t>(G * G));
  std::int16_t* sq = buf.data() + pad;  // sq[-pad .. w + pad)
  const std::int16_t gg = static_cast<std::int16_t>(G * G);
  for (int r = out.row_min; r <= out.row_max; ++r) {
    const std::int16_t* gr = g.data() + static_cast<std::size_t>(r) * w;
    for (int c = gc0; c <= gc1; ++c) sq[c] = static_cast<std::int16_t>(gr[c] * gr[c]);
    std::int32_t* dr = d2.data() + static_cast<std::size_t>(r) * w;
    // Blocks of B cells, the running minimum in registers (B = 128: the fewest instructions of
    // 16 .. 128 under callgrind, with both kernels). A block whose window holds no column
    // distance below G is G^2 throughout (every term is >= G^2).
    constexpr int B = 128;
    int cb = out.col_min;
    for (; cb + B <= out.col_max + 1; cb += B) {
      std::int16_t mn = gg;
      for (int i = -pad; i < B + pad; ++i) mn = std::min(mn, sq[cb + i]);
      if (mn >= gg) {
        for (int i = 0; i < B; ++i) dr[cb + i] = gg;
        continue;
      }
      std::int16_t acc[B];
      for (int i = 0; i < B; ++i) acc[i] = sq[cb + i];
      for (int k = 1; k < G; ++k) {
        const std::int16_t kk = static_cast<std::int16_t>(k * k);
        const std::int16_t* lo = sq + cb - k;
        const std::int16_t* hi = sq + cb + k;
        for (int i = 0; i < B; ++i) acc[i] = std::min(acc[i], static_cast<std::int16_t>(std::min(lo[i], hi[i]) + kk));
      }
      for (int i = 0; i < B; ++i) dr[cb + i] = acc[i];
    }
    for (int c = cb; c <= out.col_max; ++c) {
      std::int16_t m = sq[c];
      for (int k = 1; k < G; ++k)
        m = std::min(m, static_cast<std::int16_t>(std::min(sq[c - k], sq[c + k]) + static_cast<std::int16_t>(k * k)));
      dr[c] = m;
    }
  }
}

void clampedDistanceTransformScalar(Workspace& ws, const std::vector<std::uint8_t>& feature, int w, int h, int G,
                                    const CellBox& out, std::vector<std::int32_t>& d2) {
  clampedDistanceTransformBody(ws, feature, w, h, G, out, d2);
}

#ifdef RANGENAV_CSPACE_X86
__attribute__((target("avx2"))) void clampedDistanceTransformAvx2(Workspace& ws, const std::vector<std::uint8_t>& feature,
                                                                  int w, int h, int G, const CellBox& out,
                                                                  std::vector<std::int32_t>& d2) {
  clampedDistanceTransformBody(ws, feature, w, h, G, out, d2);
}
#endif

/// d2 = min(exact squared distance, G^2) at least, exact below G^2: the windowed transform when
/// G is small, else the exact one (which is exact everywhere, kInf without features).
/// The windowed transform fills only the cells of `out` (window coordinates; the rest of d2 is
/// left unspecified), the exact one the whole window.
void boundedDistanceTransform(Workspace& ws, const std::vector<std::uint8_t>& feature, int w, int h, int G, bool avx2,
                              const CellBox& out, std::vector<std::int32_t>& d2) {
  if (G >= 1 && G <= kMaxWindowedClamp) {
#ifdef RANGENAV_CSPACE_X86
    if (avx2) {
      clampedDistanceTransformAvx2(ws, feature, w, h, G, out, d2);
      return;
    }
#endif
    (void)avx2;
    clampedDistanceTransformScalar(ws, feature, w, h, G, out, d2);
  } else {
    distanceTransform(ws, feature, w, h, d2);
  }
}

/// run_masks[shift * (kMaxRun + 1) + len]: bits shift .. shift + len - 1 set (shift < 8, len <= kMaxRun).
const std::array<std::uint64_t, 8 * (kMaxRun + 1)> run_masks = [] {
  std::array<std::uint64_t, 8 * (kMaxRun + 1)> m{};
  for (int sh = 0; sh < 8; ++sh)
    for (int len = 1; len <= kMaxRun; ++len) m[static_cast<std::size_t>(sh * (kMaxRun + 1) + len)] = (~std::uint64_t{0} >> (64 - len)) << sh;
  return m;
}();

/// Builds (or keeps) the line table for radius R [cells] (R <= kMaxBlindCells): for every
/// canonical offset the supercover cells strictly between the ends, grouped into runs of
/// consecutive cells along the major axis (x) at the same minor coordinate (y), at most kMaxRun
/// long, the runs ordered from the far end (the frontier cell's) back to the robot: on the office
/// map a blocked line is blocked near the frontier more often (5.9 runs read per blocked line
/// against 7.2 from both ends inwards).
void buildLineTable(Workspace& ws, int R, double blind2) {
  if (ws.table_radius == R && ws.table_blind2 == blind2) return;
  const int side = R + 1;
  ws.line_start.assign(static_cast<std::size_t>(side) * side + 1, 0);
  ws.line_runs.clear();
  std::vector<std::array<int, 2>> cells;  // (y, x)
  std::vector<LineRun> runs;
  for (int dy = 0; dy <= R; ++dy)
    for (int dx = 0; dx <= R; ++dx) {
      const std::size_t key = static_cast<std::size_t>(dy) * side + dx;
      ws.line_start[key] = static_cast<std::int32_t>(ws.line_runs.size());
      if (dy > dx || static_cast<double>(dx * dx + dy * dy) > blind2) continue;
      cells.clear();
      forEachLineCell(Eigen::Vector2i(0, 0), Eigen::Vector2i(dx, dy), [&](int x, int y) {
        if ((x || y) && (x != dx || y != dy)) cells.push_back({y, x});
        return true;
      });
      std::sort(cells.begin(), cells.end());
      runs.clear();
      for (std::size_t k = 0; k < cells.size();) {
        std::size_t e = k + 1;
        while (e < cells.size() && cells[e][0] == cells[k][0] && cells[e][1] == cells[e - 1][1] + 1 &&
               static_cast<int>(e - k) < kMaxRun)
          ++e;
        runs.push_back({static_cast<std::uint8_t>(cells[k][0]), static_cast<std::uint8_t>(cells[k][1]),
                        static_cast<std::uint8_t>(cells[k][1] + static_cast<int>(e - k)), static_cast<std::uint8_t>(e - k)});
        k = e;
      }
      for (std::size_t k = runs.size(); k-- > 0;) ws.line_runs.push_back(runs[k]);
    }
  ws.line_start.back() = static_cast<std::int32_t>(ws.line_runs.size());
  ws.table_radius = R;
  ws.table_blind2 = blind2;
}

/// The non-Empty bits of the window (row-major, `rs` bytes a row) from the occ/unk bytes (0/1),
/// and their transpose (`cs` bytes a row, one row per window column). Both zero-padded.
void buildBits(Workspace& ws, int ww, int wh, int rs, int cs) {
  static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the bit rows are read with little-endian 64-bit loads");
  ws.row_bits.assign(static_cast<std::size_t>(wh) * rs + 16, 0);
  ws.col_bits.assign(static_cast<std::size_t>(ww) * cs + 16, 0);
  const std::uint8_t* occ = ws.occ.data();
  const std::uint8_t* unk = ws.unk.data();
  for (int r = 0; r < wh; ++r) {
    const std::uint8_t* o = occ + static_cast<std::size_t>(r) * ww;
    const std::uint8_t* u = unk + static_cast<std::size_t>(r) * ww;
    std::uint8_t* dst = ws.row_bits.data() + static_cast<std::size_t>(r) * rs;
    int c = 0;
    for (; c + 8 <= ww; c += 8) {
      std::uint64_t a, b;
      std::memcpy(&a, o + c, 8);
      std::memcpy(&b, u + c, 8);
      // Bytes 0/1 -> bit i = byte i.
      dst[c >> 3] = static_cast<std::uint8_t>(((a | b) * 0x0102040810204080ULL) >> 56);
    }
    for (; c < ww; ++c)
      if (o[c] | u[c]) dst[c >> 3] = static_cast<std::uint8_t>(dst[c >> 3] | (1u << (c & 7)));
  }
  // 8 x 8 bit blocks: byte i of x = row 8 r8 + i (bit j = column 8 j8 + j); transposed, byte j =
  // column 8 j8 + j (bit i = row 8 r8 + i).
  const int bytes_per_row = (ww + 7) / 8;
  for (int r8 = 0; r8 * 8 < wh; ++r8)
    for (int j8 = 0; j8 < bytes_per_row; ++j8) {
      std::uint64_t x = 0;
      for (int i = 0; i < 8 && r8 * 8 + i < wh; ++i)
        x |= static_cast<std::uint64_t>(ws.row_bits[static_cast<std::size_t>(r8 * 8 + i) * rs + j8]) << (8 * i);
      if (!x) continue;
      std::uint64_t t = (x ^ (x >> 7)) & 0x00AA00AA00AA00AAULL;
      x = x ^ t ^ (t << 7);
      t = (x ^ (x >> 14)) & 0x0000CCCC0000CCCCULL;
      x = x ^ t ^ (t << 14);
      t = (x ^ (x >> 28)) & 0x00000000F0F0F0F0ULL;
      x = x ^ t ^ (t << 28);
      for (int j = 0; j < 8 && j8 * 8 + j < ww; ++j)
        ws.col_bits[static_cast<std::size_t>(j8 * 8 + j) * cs + r8] = static_cast<std::uint8_t>(x >> (8 * j));
    }
}

/// Candidate filter of the visibility search: writes the indices k in [k0, k1) of the frontier
/// cells (fxy: interleaved window col, row) with |ex| + |ey| >= g0 and ex^2 + ey^2 <= b2, where
/// (ex, ey) = cell - (c, r); returns their number (<= k1 - k0). Reads fxy up to 8 cells past k1.
int filterCandidatesScalar(const std::int16_t* fxy, int k0, int k1, int c, int r, int g0, int b2, std::int32_t* out) {
  int n = 0;
  for (int k = k0; k < k1; ++k) {
    const int ex = fxy[2 * k] - c, ey = fxy[2 * k + 1] - r;
    out[n] = k;
    n += static_cast<int>((std::abs(ex) + std::abs(ey) >= g0) & (ex * ex + ey * ey <= b2));
  }
  return n;
}

#ifdef RANGENAV_CSPACE_X86
/// The same, eight cells at a time: (ex, ey) in int16 pairs, ex^2 + ey^2 and |ex| + |ey| by
/// pairwise multiply-add into int32 (|ex|, |ey| <= R_blind + 16 in every lane that counts).
__attribute__((target("avx2"))) int filterCandidatesAvx2(const std::int16_t* fxy, int k0, int k1, int c, int r, int g0,
                                                         int b2, std::int32_t* out) {
  const __m256i cr = _mm256_set1_epi32(static_cast<int>((static_cast<std::uint32_t>(r) << 16) | static_cast<std::uint32_t>(c & 0xFFFF)));
  const __m256i ones = _mm256_set1_epi16(1);
  const __m256i g0m1 = _mm256_set1_epi32(g0 - 1), b2p1 = _mm256_set1_epi32(b2 + 1);
  int n = 0;
  for (int k = k0; k < k1; k += 8) {
    const __m256i v = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(fxy + 2 * static_cast<std::ptrdiff_t>(k)));
    const __m256i e = _mm256_sub_epi16(v, cr);
    const __m256i d2 = _mm256_madd_epi16(e, e);
    const __m256i l1 = _mm256_madd_epi16(_mm256_abs_epi16(e), ones);
    const __m256i ok = _mm256_and_si256(_mm256_cmpgt_epi32(l1, g0m1), _mm256_cmpgt_epi32(b2p1, d2));
    unsigned m = static_cast<unsigned>(_mm256_movemask_ps(_mm256_castsi256_ps(ok)));
    if (k1 - k < 8) m &= (1u << (k1 - k)) - 1u;
    while (m) {
      out[n++] = k + __builtin_ctz(m);
      m &= m - 1;
    }
  }
  return n;
}
#endif

/// e[c] = cell c is Empty (c in 0 .. n-1; e[-1] and e[n] set by the caller), out[c] = e[c-1] | e[c] | e[c+1].
__attribute__((always_inline)) inline void dilateEmptyRowBody(int n, const Cell* __restrict__ row, std::uint8_t* __restrict__ e,
                                                              std::uint8_t* __restrict__ out) {
  for (int c = 0; c < n; ++c) e[c] = row[c] == Cell::Empty;
  for (int c = 0; c < n; ++c) out[c] = static_cast<std::uint8_t>(e[c - 1] | e[c] | e[c + 1]);
}

/// Feature bytes of one window row: Occupied, Unknown, frontier (Unknown with an Empty cell in
/// the 3 x 3 block: up | mid | down are the row-dilated Empty flags of the three rows).
__attribute__((always_inline)) inline void featureRowBody(int n, const Cell* __restrict__ row, const std::uint8_t* __restrict__ up,
                                                          const std::uint8_t* __restrict__ mid,
                                                          const std::uint8_t* __restrict__ down, std::uint8_t* __restrict__ occ,
                                                          std::uint8_t* __restrict__ unk, std::uint8_t* __restrict__ fr) {
  for (int c = 0; c < n; ++c) {
    const Cell cell = row[c];
    occ[c] = cell == Cell::Occupied;
    const std::uint8_t u = cell == Cell::Unknown;
    unk[c] = u;
    fr[c] = static_cast<std::uint8_t>(u & (up[c] | mid[c] | down[c]));
  }
}

void dilateEmptyRowScalar(int n, const Cell* row, std::uint8_t* e, std::uint8_t* out) { dilateEmptyRowBody(n, row, e, out); }
void featureRowScalar(int n, const Cell* row, const std::uint8_t* up, const std::uint8_t* mid, const std::uint8_t* down,
                      std::uint8_t* occ, std::uint8_t* unk, std::uint8_t* fr) {
  featureRowBody(n, row, up, mid, down, occ, unk, fr);
}
#ifdef RANGENAV_CSPACE_X86
__attribute__((target("avx2"))) void dilateEmptyRowAvx2(int n, const Cell* row, std::uint8_t* e, std::uint8_t* out) {
  dilateEmptyRowBody(n, row, e, out);
}
__attribute__((target("avx2"))) void featureRowAvx2(int n, const Cell* row, const std::uint8_t* up, const std::uint8_t* mid,
                                                    const std::uint8_t* down, std::uint8_t* occ, std::uint8_t* unk,
                                                    std::uint8_t* fr) {
  featureRowBody(n, row, up, mid, down, occ, unk, fr);
}
#else
void dilateEmptyRowAvx2(int n, const Cell* row, std::uint8_t* e, std::uint8_t* out) { dilateEmptyRowBody(n, row, e, out); }
void featureRowAvx2(int n, const Cell* row, const std::uint8_t* up, const std::uint8_t* mid, const std::uint8_t* down,
                    std::uint8_t* occ, std::uint8_t* unk, std::uint8_t* fr) {
  featureRowBody(n, row, up, mid, down, occ, unk, fr);
}
#endif

/// Table lookups, kept out of the AVX2 function on purpose: a gather is slower than scalar loads
/// on CPUs with the gather data sampling mitigation.
__attribute__((noinline)) void clearanceRow(int n, const std::int32_t* d2o, const float* table, std::int32_t last,
                                            float* clearance) {
  for (int i = 0; i < n; ++i) clearance[i] = table[std::min(d2o[i], last)];
}

/// The per-cell outputs of one row of n cells: clearance [m] from the table of squared distances
/// (index clamped to `last`, the capped value), plannable (not Occupied, d2occ >= rho2i), overlap
/// (Unknown, or d2unk < rho2i), the class without visibility (Unknown, Collision, else
/// VisionSafe) and need[i] = 1 where a VisionSafe cell is within geo_limit of the frontier and
/// needs the visibility search. Written so that the compiler vectorises it.
__attribute__((always_inline)) inline void cellRowBody(int n, const Cell* __restrict__ cl, const std::int32_t* __restrict__ d2o,
                                                       const std::int32_t* __restrict__ d2u, const std::uint16_t* __restrict__ geo,
                                                       const float* table, std::int32_t last, std::int32_t rho2i,
                                                       std::uint16_t geo_limit, float* clearance,
                                                       std::uint8_t* __restrict__ plannable, std::uint8_t* __restrict__ overlap,
                                                       ConfigClass* __restrict__ cls, std::uint8_t* __restrict__ need) {
  clearanceRow(n, d2o, table, last, clearance);
  for (int i = 0; i < n; ++i) {
    const std::uint8_t cell = static_cast<std::uint8_t>(cl[i]);
    const std::uint8_t unk = cell == static_cast<std::uint8_t>(Cell::Unknown);
    const std::uint8_t occ = cell == static_cast<std::uint8_t>(Cell::Occupied);
    const std::uint8_t pl = static_cast<std::uint8_t>((occ ^ 1) & (d2o[i] >= rho2i));
    const std::uint8_t ov = static_cast<std::uint8_t>(unk | (d2u[i] < rho2i));
    plannable[i] = pl;
    overlap[i] = ov;
    const std::uint8_t free = static_cast<std::uint8_t>(pl & (ov ^ 1));  // implies not Unknown
    static_assert(static_cast<int>(ConfigClass::Collision) == 0 && static_cast<int>(ConfigClass::VisionSafe) == 2 &&
                      static_cast<int>(ConfigClass::Unknown) == 3,
                  "class codes");
    cls[i] = static_cast<ConfigClass>(unk ? 3 : 2 * free);
    need[i] = static_cast<std::uint8_t>(free & (geo[i] <= geo_limit));
  }
}

void cellRowScalar(int n, const Cell* cl, const std::int32_t* d2o, const std::int32_t* d2u, const std::uint16_t* geo,
                   const float* table, std::int32_t last, std::int32_t rho2i, std::uint16_t geo_limit, float* clearance,
                   std::uint8_t* plannable, std::uint8_t* overlap, ConfigClass* cls, std::uint8_t* need) {
  cellRowBody(n, cl, d2o, d2u, geo, table, last, rho2i, geo_limit, clearance, plannable, overlap, cls, need);
}

#ifdef RANGENAV_CSPACE_X86
__attribute__((target("avx2"))) void cellRowAvx2(int n, const Cell* cl, const std::int32_t* d2o, const std::int32_t* d2u,
                                                 const std::uint16_t* geo, const float* table, std::int32_t last,
                                                 std::int32_t rho2i, std::uint16_t geo_limit, float* clearance,
                                                 std::uint8_t* plannable, std::uint8_t* overlap, ConfigClass* cls,
                                                 std::uint8_t* need) {
  cellRowBody(n, cl, d2o, d2u, geo, table, last, rho2i, geo_limit, clearance, plannable, overlap, cls, need);
}
#else
void cellRowAvx2(int n, const Cell* cl, const std::int32_t* d2o, const std::int32_t* d2u, const std::uint16_t* geo,
                 const float* table, std::int32_t last, std::int32_t rho2i, std::uint16_t geo_limit, float* clearance,
                 std::uint8_t* plannable, std::uint8_t* overlap, ConfigClass* cls, std::uint8_t* need) {
  cellRowBody(n, cl, d2o, d2u, geo, table, last, rho2i, geo_limit, clearance, plannable, overlap, cls, need);
}
#endif

bool cpuHas(CSpaceKernel k) {
#ifdef RANGENAV_CSPACE_X86
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (k == CSpaceKernel::Avx2) return avx2;
#endif
  return k == CSpaceKernel::Scalar || k == CSpaceKernel::Auto;
}

/// The kernel a classification runs: the requested one (ConfigError if the CPU lacks it), Auto resolved.
CSpaceKernel resolveKernel(CSpaceKernel k) {
  if (!cpuHas(k))
    throw ConfigError(std::string("CSpace: kernel '") + toString(k) + "' is not supported on this CPU or build");
  return k == CSpaceKernel::Auto ? cspaceKernelAuto() : k;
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
  const CSpaceKernel kernel = resolveKernel(cs.config.kernel);
  const bool avx2 = kernel == CSpaceKernel::Avx2;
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
  std::vector<std::uint8_t>& is_empty = ws.g8;  // Empty flags of window columns -1 .. ww of one row
  is_empty.resize(static_cast<std::size_t>(ww) + 2);
  auto dilatedEmptyRow = [&](int gy, std::uint8_t* out) {  // out[c] for window columns
    if (gy < 0 || gy >= grid.height) {
      std::fill(out, out + ww, std::uint8_t{0});
      return;
    }
    const Cell* row = cells + static_cast<std::size_t>(gy) * gw + win.col_min;
    std::uint8_t* e = is_empty.data() + 1;
    e[-1] = win.col_min > 0 && row[-1] == Cell::Empty;
    e[ww] = win.col_max + 1 < gw && row[ww] == Cell::Empty;
    (avx2 ? dilateEmptyRowAvx2 : dilateEmptyRowScalar)(ww, row, e, out);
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
    (avx2 ? featureRowAvx2 : featureRowScalar)(ww, row, rows3[0], rows3[1], rows3[2], ws.occ.data() + o, ws.unk.data() + o,
                                               ws.fr.data() + o);
    std::uint8_t* t = rows3[0];
    rows3[0] = rows3[1];
    rows3[1] = rows3[2];
    rows3[2] = t;
  }
  // The consumers below only need d2occ exactly below max(cap, rho)^2 (clearance, plannable) and
  // d2unk exactly below rho^2 (overlap): clamped transforms give identical results.
  // Only the area's distances are read (in window coordinates below).
  const CellBox area_w{area.col_min - win.col_min, area.row_min - win.row_min, area.col_max - win.col_min,
                       area.row_max - win.row_min};
  boundedDistanceTransform(ws, ws.occ, ww, wh, rad.clamp_occ, avx2, area_w, ws.d2occ);
  boundedDistanceTransform(ws, ws.unk, ww, wh, rad.clamp_unk, avx2, area_w, ws.d2unk);
  const std::vector<std::int32_t>& d2occ = ws.d2occ;
  const std::vector<std::int32_t>& d2unk = ws.d2unk;

  // Pruning bound. A directly visible frontier cell F is joined to the robot cell C by its
  // supercover: a 4-connected chain of Empty cells of exactly |dx| + |dy| steps (at a lattice
  // corner both side cells belong to it). So the 4-connected path length `geo` from the frontier
  // through Empty cells satisfies geo(C) <= |dx| + |dy| <= sqrt(2) R_blind for every F that C
  // sees, and a frontier cell nearer than geo(C) in |dx| + |dy| cannot be seen. The chain lies in
  // the bounding box of C and F, inside the window, so a search confined to the window gives a
  // geo(C) that is still <= |dx| + |dy| for every visible F: pruning never changes the answer.
  // The frontier is sparse: runs of eight non-frontier cells are skipped a word at a time.
  auto forEachFrontier = [&](auto&& visit) {
    for (int r = 0; r < wh; ++r) {
      const std::uint8_t* f = ws.fr.data() + static_cast<std::size_t>(r) * ww;
      int c = 0;
      for (; c + 8 <= ww; c += 8) {
        std::uint64_t word;
        std::memcpy(&word, f + c, 8);
        if (!word) continue;
        for (int i = 0; i < 8; ++i)
          if (f[c + i]) visit(c + i, r);
      }
      for (; c < ww; ++c)
        if (f[c]) visit(c, r);
    }
  };
  // Frontier cells bucketed in 16 x 16 tiles (CSR, row-major over the tiles, so the tiles of a
  // tile row are one contiguous range) for the disc queries; 8 padding cells for the vector filter.
  constexpr int T = 16;
  const int tx_n = (ww + T - 1) / T, ty_n = (wh + T - 1) / T;
  ws.tile_start.assign(static_cast<std::size_t>(tx_n) * ty_n + 1, 0);
  forEachFrontier([&](int c, int r) { ++ws.tile_start[static_cast<std::size_t>(r / T) * tx_n + c / T + 1]; });
  for (std::size_t t = 1; t < ws.tile_start.size(); ++t) ws.tile_start[t] += ws.tile_start[t - 1];
  ws.tile_fill.assign(ws.tile_start.begin(), ws.tile_start.end() - 1);
  ws.frontier.assign(2 * (static_cast<std::size_t>(ws.tile_start.back()) + 8), 0);
  forEachFrontier([&](int c, int r) {
    const std::size_t k = static_cast<std::size_t>(ws.tile_fill[static_cast<std::size_t>(r / T) * tx_n + c / T]++);
    ws.frontier[2 * k] = static_cast<std::int16_t>(c);
    ws.frontier[2 * k + 1] = static_cast<std::int16_t>(r);
  });
  // Far outside any window: touches() is false until a line records a real blocker.
  ws.last_blocker.assign(static_cast<std::size_t>(ws.tile_start.back()), {std::int16_t{-30000}, std::int16_t{-30000}});
  const std::int16_t* fxy = ws.frontier.data();
  const std::int32_t* tile_start = ws.tile_start.data();

  // The search runs on the window padded by one blocked cell on every side (no bounds tests):
  // padded index p = (r + 1) * pw + c + 1. open[p] = 1: an Empty cell not reached yet.
  const int geo_max = static_cast<int>(std::floor(std::sqrt(2.0 * rad.blind2)));
  constexpr std::uint16_t kFar = 0xFFFF;
  const int pw = ww + 2;
  const std::size_t pn = static_cast<std::size_t>(pw) * (wh + 2);
  ws.geo.assign(pn, kFar);
  ws.geo_src.resize(pn);
  std::vector<std::uint8_t>& open = ws.open;
  open.assign(pn, 0);
  for (int r = 0; r < wh; ++r) {
    const std::uint8_t* o = ws.occ.data() + static_cast<std::size_t>(r) * ww;
    const std::uint8_t* u = ws.unk.data() + static_cast<std::size_t>(r) * ww;
    std::uint8_t* dst = open.data() + static_cast<std::size_t>(r + 1) * pw + 1;
    for (int c = 0; c < ww; ++c) dst[c] = static_cast<std::uint8_t>((o[c] | u[c]) ^ 1);
  }
  ws.queue.clear();
  for (std::int32_t k = 0; k < ws.tile_start.back(); ++k) {
    const std::int32_t p = (fxy[2 * k + 1] + 1) * pw + fxy[2 * k] + 1;
    ws.geo[static_cast<std::size_t>(p)] = 0;
    ws.geo_src[static_cast<std::size_t>(p)] = k;  // the frontier cell's index in `frontier`
    ws.queue.push_back(p);
  }
  {
    std::uint16_t* geo = ws.geo.data();
    std::int32_t* src = ws.geo_src.data();
    std::uint8_t* op = open.data();
    for (std::size_t head = 0; head < ws.queue.size(); ++head) {
      const std::int32_t a = ws.queue[head];
      const int d = geo[a] + 1;
      if (d > geo_max) break;  // FIFO: every later entry is at least as far
      const std::int32_t nbr[4] = {a - 1, a + 1, a - pw, a + pw};
      for (const std::int32_t b : nbr) {
        if (!op[b]) continue;  // not Empty, or reached
        op[b] = 0;
        geo[b] = static_cast<std::uint16_t>(d);
        src[b] = src[a];
        ws.queue.push_back(b);
      }
    }
  }


  const int R = rad.blind;
  buildLineTable(ws, R, rad.blind2);
  const int side = R + 1;
  const std::int32_t* line_start = ws.line_start.data();
  const LineRun* line_runs = ws.line_runs.data();
  const int rs = (ww + 63) / 64 * 8, cstride = (wh + 63) / 64 * 8;
  buildBits(ws, ww, wh, rs, cstride);
  const std::uint8_t* row_bits = ws.row_bits.data();
  const std::uint8_t* col_bits = ws.col_bits.data();
  // Integer forms of the radius tests: d2 <= blind2 <=> d2 <= b2 for integer d2.
  const int b2 = static_cast<int>(std::floor(rad.blind2));
  std::vector<int> half_width(static_cast<std::size_t>(R) + 1, -1);  // largest x with x^2 + y^2 <= b2, by y
  for (int y = 0; y <= R; ++y) {
    if (y * y > b2) break;
    int x = static_cast<int>(std::sqrt(static_cast<double>(b2 - y * y)));
    while (x * x + y * y > b2) --x;
    while ((x + 1) * (x + 1) + y * y <= b2) ++x;
    half_width[static_cast<std::size_t>(y)] = x;
  }
  // Is window cell (c, r) able to see the cell (ex, ey) away directly? The octant entry of
  // (|ex|, |ey|) (swapped when |ey| > |ex|) mapped back: its runs lie along the major axis, i.e.
  // in the row-major bits (x major) or the column-major ones (y major); every run's bits must be 0.
  std::array<std::int16_t, 2> blocker{};  // the non-Empty cell the last blocked line met
  auto sees = [&](int c, int r, int ex, int ey) {
    const int ax = ex < 0 ? -ex : ex, ay = ey < 0 ? -ey : ey;
    const bool ymajor = ay > ax;
    const std::ptrdiff_t stride = ymajor ? cstride : rs;
    const std::size_t key = ymajor ? static_cast<std::size_t>(ax) * side + ay : static_cast<std::size_t>(ay) * side + ax;
    const int major = ymajor ? r : c, minor = ymajor ? c : r;
    const bool down = ymajor ? ey < 0 : ex < 0;  // the major coordinate decreases along the line
    const int minor_step = (ymajor ? ex < 0 : ey < 0) ? -1 : 1;
    const std::uint8_t* base = (ymajor ? col_bits : row_bits) + static_cast<std::ptrdiff_t>(minor) * stride;
    const std::ptrdiff_t rstep = minor_step * stride;
    const int a0 = down ? major + 1 : major;  // first bit: a0 - end going down, a0 + major0 going up
    for (std::int32_t k = line_start[key]; k < line_start[key + 1]; ++k) {
      const LineRun u = line_runs[k];
      const int s0 = down ? a0 - u.end : a0 + u.major0;
      std::uint64_t word;
      std::memcpy(&word, base + u.minor * rstep + (s0 >> 3), 8);
      // Bits s0 & 7 .. s0 & 7 + len - 1 of the word, by a table of masks (no variable shifts).
      const std::uint64_t hit = word & run_masks[(s0 & 7) * (kMaxRun + 1) + u.len];
      if (hit) {
        const int at = (s0 & ~7) + __builtin_ctzll(hit);  // a non-Empty cell on the line
        const int row = minor + minor_step * u.minor;
        if (ymajor) blocker = {static_cast<std::int16_t>(row), static_cast<std::int16_t>(at)};
        else blocker = {static_cast<std::int16_t>(at), static_cast<std::int16_t>(row)};
        return false;
      }
    }
    return true;
  };
  // Does the closed square of window cell b touch the segment from (c, r) to (c + ex, r + ey)?
  // Reflected to ex, ey >= 0 (p = b - (c, r) reflected alike): 0 <= px <= ex, 0 <= py <= ey and
  // the line passes within half a cell in the max norm, |2 (px ey - py ex)| <= ex + ey. Exactly
  // the supercover (tests/planning check it against forEachLineCell).
  auto touches = [](std::array<std::int16_t, 2> b, int c, int r, int ex, int ey) {
    int px = b[0] - c, py = b[1] - r;
    if (ex < 0) {
      ex = -ex;
      px = -px;
    }
    if (ey < 0) {
      ey = -ey;
      py = -py;
    }
    const int cross = 2 * (px * ey - py * ex);
    return (px >= 0) & (px <= ex) & (py >= 0) & (py <= ey) & (cross <= ex + ey) & (-cross <= ex + ey);
  };
  const auto filter = avx2 ?
#ifdef RANGENAV_CSPACE_X86
                           filterCandidatesAvx2
#else
                           filterCandidatesScalar
#endif
                           : filterCandidatesScalar;
  constexpr int kBlock = 64;
  std::int32_t picked[kBlock];
  // Is any frontier cell within R_blind of window cell (c, r) directly visible?
  // Frontier cell k from (c, r): first the cell that blocked its last line (neighbouring robot
  // cells are mostly blocked from a frontier cell by the same cell), then the line itself.
  auto seesCandidate = [&](int c, int r, std::int32_t k) {
    const int ex = fxy[2 * k] - c, ey = fxy[2 * k + 1] - r;
    std::array<std::int16_t, 2>& last = ws.last_blocker[static_cast<std::size_t>(k)];
    if (touches(last, c, r, ex, ey)) return false;
    if (sees(c, r, ex, ey)) return true;
    last = blocker;
    return false;
  };
  std::int32_t last_seen = -1;  // the frontier cell a cell of row last_seen_row saw
  int last_seen_row = -1;
  auto seesFrontier = [&](int c, int r) {
    // The frontier cell the shortest path comes from first: most cells near a frontier see it.
    const std::size_t pi = static_cast<std::size_t>(r + 1) * pw + c + 1;
    const int g0 = ws.geo[pi];
    const std::int32_t nf = ws.geo_src[pi];
    {
      const int ex = fxy[2 * nf] - c, ey = fxy[2 * nf + 1] - r;
      if (ex * ex + ey * ey <= b2 && seesCandidate(c, r, nf)) {
        last_seen = nf;
        last_seen_row = r;
        return true;
      }
    }
    // Then the one the previous cell of the row saw.
    if (last_seen_row == r && last_seen != nf) {
      const int ex = fxy[2 * last_seen] - c, ey = fxy[2 * last_seen + 1] - r;
      if (ex * ex + ey * ey <= b2 && seesCandidate(c, r, last_seen)) return true;
    }
    const int ty0 = std::max(0, (r - R) / T), ty1 = std::min(ty_n - 1, (r + R) / T);
    for (int ty = ty0; ty <= ty1; ++ty) {
      const int y0 = ty * T, y1 = y0 + T - 1;
      const int ddy = std::max({0, y0 - r, r - y1});
      if (ddy > R) continue;
      const int hw = half_width[static_cast<std::size_t>(ddy)];
      if (hw < 0) continue;
      // The tiles of this row within hw columns of c: a contiguous range of frontier cells.
      const int tx0 = std::max(0, c - hw) / T, tx1 = std::min(ww - 1, c + hw) / T;
      const int k0 = tile_start[static_cast<std::size_t>(ty) * tx_n + tx0];
      const int k1 = tile_start[static_cast<std::size_t>(ty) * tx_n + tx1 + 1];
      for (int kb = k0; kb < k1; kb += kBlock) {
        // Candidates: |ex| + |ey| >= g0 (nearer ones cannot be seen, see geo above), within R_blind.
        const int n = filter(fxy, kb, std::min(k1, kb + kBlock), c, r, g0, b2, picked);
        for (int i = 0; i < n; ++i)
          if (seesCandidate(c, r, picked[i])) {
            last_seen = picked[i];
            last_seen_row = r;
            return true;
          }
      }
    }
    return false;
  };

  // Per-cell outputs. Integer thresholds: d2 >= rho2 <=> d2 >= ceil(rho2) for integer d2; the
  // clearance of a squared distance from a table of the same float expression.
  const std::int32_t rho2i = static_cast<std::int32_t>(std::ceil(rad.rho2));
  if (ws.clearance_cap != rad.cap || ws.clearance_res != grid.resolution_m) {
    const float resf = static_cast<float>(grid.resolution_m);
    // Entries up to floor(cap^2) + 1: the last is >= cap^2, i.e. the capped value for every larger d2.
    const std::size_t nt = static_cast<std::size_t>(std::floor(rad.cap * rad.cap)) + 2;
    ws.clearance_of_d2.resize(nt);
    for (std::size_t d = 0; d < nt; ++d) {
      const double d2o = static_cast<double>(d);
      ws.clearance_of_d2[d] = d2o >= rad.cap * rad.cap ? static_cast<float>(rad.cap) * resf
                                                       : static_cast<float>(std::sqrt(d2o)) * resf;
    }
    ws.clearance_cap = rad.cap;
    ws.clearance_res = grid.resolution_m;
  }
  const float* clearance_of_d2 = ws.clearance_of_d2.data();
  const std::int32_t clearance_last = static_cast<std::int32_t>(ws.clearance_of_d2.size()) - 1;
  const std::uint16_t geo_limit = static_cast<std::uint16_t>(geo_max);
  ws.need.resize(static_cast<std::size_t>(area.col_max - area.col_min) + 1);
  for (int gy = area.row_min; gy <= area.row_max; ++gy) {
    const int r = gy - win.row_min;
    const int c0 = area.col_min - win.col_min, n = area.col_max - area.col_min + 1;
    const std::size_t w0 = static_cast<std::size_t>(r) * ww + c0;
    const std::size_t g0 = grid.index(area.col_min, gy);
    const Cell* cl = cells + g0;
    const std::int32_t* d2o = d2occ.data() + w0;
    const std::int32_t* d2u = d2unk.data() + w0;
    const std::uint16_t* geo = ws.geo.data() + static_cast<std::size_t>(r + 1) * pw + 1 + c0;
    float* clearance = cs.clearance_m.data() + g0;
    std::uint8_t* plannable = cs.plannable.data() + g0;
    std::uint8_t* overlap = cs.overlaps_unknown.data() + g0;
    ConfigClass* cls = cs.classes.data() + g0;
    std::uint8_t* need = ws.need.data();
    if (avx2) cellRowAvx2(n, cl, d2o, d2u, geo, clearance_of_d2, clearance_last, rho2i, geo_limit, clearance, plannable, overlap, cls, need);
    else cellRowScalar(n, cl, d2o, d2u, geo, clearance_of_d2, clearance_last, rho2i, geo_limit, clearance, plannable, overlap, cls, need);
    // Search the marked cells in order (the cells needing a search are a minority: skip words).
    int i = 0;
    for (; i < n; i += 8) {
      std::uint64_t word = 0;
      if (i + 8 <= n) std::memcpy(&word, need + i, 8);
      else
        for (int j = i; j < n; ++j) word |= static_cast<std::uint64_t>(need[j]) << (8 * (j - i));
      while (word) {
        const int j = i + __builtin_ctzll(word) / 8;
        word &= word - 1;
        if (seesFrontier(c0 + j, r)) cls[j] = ConfigClass::PhysicalSafe;
      }
    }
  }
}

}  // namespace

const char* toString(CSpaceKernel k) {
  switch (k) {
    case CSpaceKernel::Auto: return "auto";
    case CSpaceKernel::Scalar: return "scalar";
    case CSpaceKernel::Avx2: return "avx2";
  }
  return "?";
}

bool cspaceKernelSupported(CSpaceKernel k) { return cpuHas(k); }

CSpaceKernel cspaceKernelAuto() { return cpuHas(CSpaceKernel::Avx2) ? CSpaceKernel::Avx2 : CSpaceKernel::Scalar; }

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
  if (grid.width > kMaxCSpaceSideCells || grid.height > kMaxCSpaceSideCells)
    throw ConfigError("CSpace: grid wider or taller than " + std::to_string(kMaxCSpaceSideCells) + " cells");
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
