#include "mapping/VoxelGrid.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <cstring>
#include <memory>
#include <optional>
#include <string>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#endif

#include "core/Error.hpp"

namespace rangenav {

namespace {

std::string key(const char* where, const char* name) { return std::string(where) + ": " + name; }


constexpr std::size_t kChunk = 2048;  ///< beams per work item
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEnded = std::numeric_limits<double>::max();  ///< AVX2 walk: above every finite crossing time

bool cpuHas(VoxelWalkKernel k) {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  static const bool avx512 = __builtin_cpu_supports("avx512f");
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (k == VoxelWalkKernel::Avx512) return avx512;
  if (k == VoxelWalkKernel::Avx2) return avx2;
#endif
  return k == VoxelWalkKernel::Scalar || k == VoxelWalkKernel::Auto;
}

/// The beams of one chunk in grid units (voxel (i,j,k) is the unit cube at (i,j,k)), one array
/// per coordinate.
struct Segments {
  std::vector<double> c[6];  ///< x0, y0, z0 (beam start), x1, y1, z1 (beam end)
  std::size_t n = 0;
  void reset(std::size_t cap) {
    n = 0;
    if (c[0].size() < cap)
      for (auto& v : c) v.resize(cap);
  }
  void push(const Eigen::Vector3d& q0, const Eigen::Vector3d& q1) {
    c[0][n] = q0.x(), c[1][n] = q0.y(), c[2][n] = q0.z(), c[3][n] = q1.x(), c[4][n] = q1.y(), c[5][n] = q1.z();
    ++n;
  }
  Eigen::Vector3d q0(std::size_t b) const { return Eigen::Vector3d(c[0][b], c[1][b], c[2][b]); }
  Eigen::Vector3d q1(std::size_t b) const { return Eigen::Vector3d(c[3][b], c[4][b], c[5][b]); }
};

/// Prepared walks of one chunk, one array per field, so that 8 lanes load at once.
struct WalkSoA {
  std::vector<double> tx, ty, tz, dtx, dty, dtz;
  std::vector<std::int64_t> idx, ix, iy, iz, nx, ny, nz;
  std::size_t n = 0;
  void reset(std::size_t cap) {
    n = 0;
    if (tx.size() >= cap) return;
    for (auto* v : {&tx, &ty, &tz, &dtx, &dty, &dtz}) v->resize(cap);
    for (auto* v : {&idx, &ix, &iy, &iz, &nx, &ny, &nz}) v->resize(cap);
  }
  void push(const detail::GridWalk& w) {
    tx[n] = w.tx, ty[n] = w.ty, tz[n] = w.tz, dtx[n] = w.dtx, dty[n] = w.dty, dtz[n] = w.dtz;
    idx[n] = w.idx, ix[n] = w.ix, iy[n] = w.iy, iz[n] = w.iz;
    nx[n] = w.nx, ny[n] = w.ny, nz[n] = w.nz;
    ++n;
  }
};

struct Scratch {
  Segments segs;
  WalkSoA soa;
};

/// The chunk scratch of the calling thread, kept from scan to scan (no allocation per scan). A
/// chunk's work calls nothing that could run another chunk on the same thread meanwhile.
inline Scratch& threadScratch() {
  static thread_local Scratch s;
  return s;
}

/// Counts of one chunk of beams and the box of voxels its walks and hits touched.
struct ChunkStats {
  std::size_t skipped_invalid = 0, truncated = 0, outside_box = 0;
  std::vector<std::size_t> hit_voxels;  ///< index of the voxel holding each hit inside the box
  std::int64_t visits = 0;
  int lo[3] = {std::numeric_limits<int>::max(), std::numeric_limits<int>::max(), std::numeric_limits<int>::max()};
  int hi[3] = {-1, -1, -1};
  void grow(int i, int j, int k) {
    lo[0] = std::min(lo[0], i), lo[1] = std::min(lo[1], j), lo[2] = std::min(lo[2], k);
    hi[0] = std::max(hi[0], i), hi[1] = std::max(hi[1], j), hi[2] = std::max(hi[2], k);
  }
};

/// Raises a voxel's mark to "passed". Walks of other threads may store the same value at once.
inline void markPassed(std::uint8_t* marks, std::ptrdiff_t i) {
  __atomic_store_n(marks + i, std::uint8_t{1}, __ATOMIC_RELAXED);
}

/// Walks to the end marking every voxel; returns the visits beyond 1 + w.remaining (edge and
/// corner crossings can visit more or fewer voxels than they take steps).
inline std::int64_t walkScalar(detail::GridWalk w, std::uint8_t* marks) {
  std::int64_t extra = 0;
  markPassed(marks, w.idx);
  while (w.remaining > 0) {
    if (w.tx < w.ty && w.tx < w.tz) w.stepX();
    else if (w.ty < w.tx && w.ty < w.tz) w.stepY();
    else if (w.tz < w.tx && w.tz < w.ty) w.stepZ();
    else {  // a tie: the reference step
      const int before = w.remaining;
      std::int64_t v = 0;
      auto visit = [&](int, int, int, std::size_t i) {
        ++v;
        markPassed(marks, static_cast<std::ptrdiff_t>(i));
      };
      w.step(visit);
      extra += v - (before - w.remaining);
      continue;
    }
    markPassed(marks, w.idx);
  }
  return extra;
}

/// Initializes the walk of one segment, counting it and growing the touched box.
inline bool prepare(const Segments& s, std::size_t b, const Eigen::Vector3i& dims, detail::GridWalk& w,
                    ChunkStats& st) {
  if (!w.init(s.q0(b), s.q1(b), dims, nullptr)) {
    ++st.outside_box;
    return false;
  }
  st.visits += 1 + w.remaining;
  st.grow(w.i, w.j, w.k);
  st.grow(w.i + w.sx * w.nx, w.j + w.sy * w.ny, w.k + w.sz * w.nz);
  return true;
}

void walkChunkScalar(Scratch& sc, const Eigen::Vector3i& dims, std::uint8_t* marks, ChunkStats& st) {
  for (std::size_t b = 0; b < sc.segs.n; ++b) {
    detail::GridWalk w;
    if (prepare(sc.segs, b, dims, w, st)) st.visits += walkScalar(w, marks);
  }
}

/// The segments [from, n) that do not fill a whole group of SIMD lanes, prepared one by one.
void prepareTail(Scratch& sc, std::size_t from, const Eigen::Vector3i& dims, ChunkStats& st) {
  for (std::size_t b = from; b < sc.segs.n; ++b) {
    detail::GridWalk w;
    if (prepare(sc.segs, b, dims, w, st)) sc.soa.push(w);
  }
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define RANGENAV_VOXEL_AVX512 1
// GCC 12 reports its own _mm512_undefined_* placeholders inside the intrinsics as uninitialized
// (GCC bug 105593); nothing here reads an undefined lane.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

/// clamp(int(floor(q)), 0, hi) per lane, as GridWalk::init computes start and end voxels.
__attribute__((target("avx512f"), always_inline)) inline __m512i floorClamp(__m512d q, __m512i hi) {
  const __m512i f =
      _mm512_cvtepi32_epi64(_mm512_cvttpd_epi32(_mm512_roundscale_pd(q, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC)));
  return _mm512_min_epi64(_mm512_max_epi64(f, _mm512_setzero_si512()), hi);
}

/// GridWalk::init of segments b .. b+7 in AVX-512 lanes, the same double operations in the same
/// order; appends the walks of the segments that touch the box to `out` and counts them in `st`.
__attribute__((target("avx512f"))) void prepareLanes(const Segments& s, std::size_t b, const Eigen::Vector3i& dims,
                                                    WalkSoA& out, ChunkStats& st) {
  const __m512d zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0), inf = _mm512_set1_pd(kInf);
  __m512d q0[3], q1[3], d[3];
  __mmask8 ok = 0xFF;
  for (int a = 0; a < 3; ++a) {
    q0[a] = _mm512_loadu_pd(s.c[a].data() + b);
    q1[a] = _mm512_loadu_pd(s.c[a + 3].data() + b);
    // finite: x - x == 0 fails for inf and NaN
    ok &= _mm512_cmp_pd_mask(_mm512_sub_pd(q0[a], q0[a]), zero, _CMP_EQ_OQ);
    ok &= _mm512_cmp_pd_mask(_mm512_sub_pd(q1[a], q1[a]), zero, _CMP_EQ_OQ);
    d[a] = _mm512_sub_pd(q1[a], q0[a]);
  }
  __m512d t0 = zero, t1 = one;
  __mmask8 flat[3];
  for (int a = 0; a < 3; ++a) {
    const __m512d na = _mm512_set1_pd(static_cast<double>(dims[a]));
    flat[a] = _mm512_cmp_pd_mask(d[a], zero, _CMP_EQ_OQ);
    // a flat axis must start inside [0, n)
    const __mmask8 out_flat = static_cast<__mmask8>(
        flat[a] & (_mm512_cmp_pd_mask(q0[a], zero, _CMP_LT_OQ) | _mm512_cmp_pd_mask(q0[a], na, _CMP_GE_OQ)));
    ok = static_cast<__mmask8>(ok & ~out_flat);
    const __mmask8 slope = static_cast<__mmask8>(~flat[a]);
    const __m512d ta0 = _mm512_div_pd(_mm512_sub_pd(zero, q0[a]), d[a]);
    const __m512d tb0 = _mm512_div_pd(_mm512_sub_pd(na, q0[a]), d[a]);
    const __mmask8 sw = _mm512_cmp_pd_mask(ta0, tb0, _CMP_GT_OQ);
    const __m512d ta = _mm512_mask_mov_pd(ta0, sw, tb0), tb = _mm512_mask_mov_pd(tb0, sw, ta0);
    t0 = _mm512_mask_mov_pd(t0, static_cast<__mmask8>(slope & _mm512_cmp_pd_mask(t0, ta, _CMP_LT_OQ)), ta);  // max
    t1 = _mm512_mask_mov_pd(t1, static_cast<__mmask8>(slope & _mm512_cmp_pd_mask(tb, t1, _CMP_LT_OQ)), tb);  // min
  }
  ok = static_cast<__mmask8>(ok & ~_mm512_cmp_pd_mask(t0, t1, _CMP_GT_OQ));
  st.outside_box += static_cast<std::size_t>(8 - __builtin_popcount(ok));
  if (!ok) return;
  const __mmask8 t0z = _mm512_cmp_pd_mask(t0, zero, _CMP_EQ_OQ), t1o = _mm512_cmp_pd_mask(t1, one, _CMP_EQ_OQ);
  const __m512i izero = _mm512_setzero_si512(), ione = _mm512_set1_epi64(1);
  __m512i v[3], st_i[3], left[3];
  __m512d tm[3], td[3];
  __m512i remaining = izero;
  for (int a = 0; a < 3; ++a) {
    const __m512d qs = _mm512_mask_mov_pd(_mm512_add_pd(q0[a], _mm512_mul_pd(t0, d[a])), t0z, q0[a]);
    const __m512d qe = _mm512_mask_mov_pd(_mm512_add_pd(q0[a], _mm512_mul_pd(t1, d[a])), t1o, q1[a]);
    const __m512i hi = _mm512_set1_epi64(dims[a] - 1);
    v[a] = floorClamp(qs, hi);
    const __m512i e = floorClamp(qe, hi);
    const __mmask8 up = _mm512_cmp_pd_mask(d[a], zero, _CMP_GT_OQ), down = _mm512_cmp_pd_mask(d[a], zero, _CMP_LT_OQ);
    st_i[a] = _mm512_mask_mov_epi64(_mm512_mask_mov_epi64(izero, up, ione), down, _mm512_set1_epi64(-1));
    const __m512i l = _mm512_mask_mov_epi64(_mm512_mask_sub_epi64(izero, up, e, v[a]), down, _mm512_sub_epi64(v[a], e));
    const __mmask8 moves = _mm512_cmpgt_epi64_mask(l, izero);  // also false for flat axes (l = 0)
    left[a] = _mm512_mask_mov_epi64(izero, moves, l);
    const __m512d face = _mm512_cvtepi32_pd(_mm512_cvtepi64_epi32(_mm512_mask_add_epi64(v[a], up, v[a], ione)));
    tm[a] = _mm512_mask_div_pd(inf, moves, _mm512_sub_pd(face, q0[a]), d[a]);
    td[a] = _mm512_mask_div_pd(inf, moves, one, _mm512_abs_pd(d[a]));
    remaining = _mm512_add_epi64(remaining, left[a]);
  }
  const __m512i stride1 = _mm512_set1_epi64(dims[0]);
  const __m512i stride2 = _mm512_set1_epi64(static_cast<std::int64_t>(dims[0]) * dims[1]);
  const __m512i idx = _mm512_add_epi64(v[0], _mm512_add_epi64(_mm512_mul_epi32(v[1], stride1), _mm512_mul_epi32(v[2], stride2)));
  const __m512i iy = _mm512_mul_epi32(st_i[1], stride1), iz = _mm512_mul_epi32(st_i[2], stride2);
  const std::size_t n = out.n;
  _mm512_mask_compressstoreu_pd(out.tx.data() + n, ok, tm[0]);
  _mm512_mask_compressstoreu_pd(out.ty.data() + n, ok, tm[1]);
  _mm512_mask_compressstoreu_pd(out.tz.data() + n, ok, tm[2]);
  _mm512_mask_compressstoreu_pd(out.dtx.data() + n, ok, td[0]);
  _mm512_mask_compressstoreu_pd(out.dty.data() + n, ok, td[1]);
  _mm512_mask_compressstoreu_pd(out.dtz.data() + n, ok, td[2]);
  _mm512_mask_compressstoreu_epi64(out.idx.data() + n, ok, idx);
  _mm512_mask_compressstoreu_epi64(out.ix.data() + n, ok, st_i[0]);
  _mm512_mask_compressstoreu_epi64(out.iy.data() + n, ok, iy);
  _mm512_mask_compressstoreu_epi64(out.iz.data() + n, ok, iz);
  _mm512_mask_compressstoreu_epi64(out.nx.data() + n, ok, left[0]);
  _mm512_mask_compressstoreu_epi64(out.ny.data() + n, ok, left[1]);
  _mm512_mask_compressstoreu_epi64(out.nz.data() + n, ok, left[2]);
  out.n = n + static_cast<std::size_t>(__builtin_popcount(ok));
  st.visits += _mm512_mask_reduce_add_epi64(ok, _mm512_add_epi64(remaining, ione));
  for (int a = 0; a < 3; ++a) {
    const __m512i end = _mm512_add_epi64(v[a], _mm512_mul_epi32(st_i[a], left[a]));
    const __m512i mn = _mm512_min_epi64(v[a], end), mx = _mm512_max_epi64(v[a], end);
    st.lo[a] = std::min(st.lo[a], static_cast<int>(_mm512_mask_reduce_min_epi64(ok, mn)));
    st.hi[a] = std::max(st.hi[a], static_cast<int>(_mm512_mask_reduce_max_epi64(ok, mx)));
  }
}

/// 8 walks in AVX-512 lanes: GridWalk's fields per lane (remaining = nx + ny + nz). Lanes not
/// walking hold the index of a voxel they already marked (or the spare slot), so that all 8 lanes
/// can be stored every step.
struct Lanes {
  __m512d tx, ty, tz, dtx, dty, dtz;
  __m512i idx, ix, iy, iz, nx, ny, nz;
  __mmask8 active;
};

__attribute__((target("avx512f"), always_inline)) inline void markLanes(std::uint8_t* marks, __m512i idx) {
  alignas(64) std::int64_t lane[8];
  _mm512_store_si512(reinterpret_cast<__m512i*>(lane), idx);
  for (int l = 0; l < 8; ++l) markPassed(marks, lane[l]);
}

__attribute__((target("avx512f"), always_inline)) inline void resetLanes(Lanes& g, std::int64_t sentinel) {
  const __m512d inf = _mm512_set1_pd(kInf);
  const __m512i zero = _mm512_setzero_si512();
  g.tx = g.ty = g.tz = g.dtx = g.dty = g.dtz = inf;
  g.idx = _mm512_set1_epi64(sentinel);
  g.ix = g.iy = g.iz = g.nx = g.ny = g.nz = zero;
  g.active = 0;
}

/// Loads the next walks of the chunk into the lanes of `free` (as many as are left); returns
/// the lanes loaded.
__attribute__((target("avx512f"), always_inline)) inline __mmask8 refillLanes(const WalkSoA& s, std::size_t& next,
                                                                            Lanes& g, __mmask8 free) {
  const std::size_t avail = s.n - next;
  while (static_cast<std::size_t>(__builtin_popcount(free)) > avail) free = static_cast<__mmask8>(free & (free - 1));
  if (!free) return 0;
  g.tx = _mm512_mask_expandloadu_pd(g.tx, free, s.tx.data() + next);
  g.ty = _mm512_mask_expandloadu_pd(g.ty, free, s.ty.data() + next);
  g.tz = _mm512_mask_expandloadu_pd(g.tz, free, s.tz.data() + next);
  g.dtx = _mm512_mask_expandloadu_pd(g.dtx, free, s.dtx.data() + next);
  g.dty = _mm512_mask_expandloadu_pd(g.dty, free, s.dty.data() + next);
  g.dtz = _mm512_mask_expandloadu_pd(g.dtz, free, s.dtz.data() + next);
  g.idx = _mm512_mask_expandloadu_epi64(g.idx, free, s.idx.data() + next);
  g.ix = _mm512_mask_expandloadu_epi64(g.ix, free, s.ix.data() + next);
  g.iy = _mm512_mask_expandloadu_epi64(g.iy, free, s.iy.data() + next);
  g.iz = _mm512_mask_expandloadu_epi64(g.iz, free, s.iz.data() + next);
  g.nx = _mm512_mask_expandloadu_epi64(g.nx, free, s.nx.data() + next);
  g.ny = _mm512_mask_expandloadu_epi64(g.ny, free, s.ny.data() + next);
  g.nz = _mm512_mask_expandloadu_epi64(g.nz, free, s.nz.data() + next);
  next += static_cast<std::size_t>(__builtin_popcount(free));
  return free;
}

/// Retires finished lanes (refilling them from the chunk), then takes one step in every walking
/// lane with the arithmetic of GridWalk::step: the axis whose crossing time is the unique
/// minimum steps; at a tie (an edge or corner crossing) every axis at the minimum steps, and a
/// lane that steps up on some axes and down on others also marks the voxel owning the crossing
/// point (GridWalk::tieStep).
__attribute__((target("avx512f"), always_inline)) inline void stepLanes(Lanes& g, const WalkSoA& s, std::size_t& next,
                                                                      std::uint8_t* marks, std::int64_t& extra) {
  const __m512i one = _mm512_set1_epi64(1);
  const __m512i left = _mm512_or_si512(g.nx, _mm512_or_si512(g.ny, g.nz));
  __mmask8 free = static_cast<__mmask8>(~g.active | _mm512_mask_testn_epi64_mask(g.active, left, left));
  while (free && next < s.n) {
    g.active = static_cast<__mmask8>(g.active & ~free);
    const __mmask8 got = refillLanes(s, next, g, free);
    g.active = static_cast<__mmask8>(g.active | got);
    markLanes(marks, g.idx);  // the first voxel of the new walks
    const __m512i l2 = _mm512_or_si512(g.nx, _mm512_or_si512(g.ny, g.nz));
    free = _mm512_mask_testn_epi64_mask(got, l2, l2);  // walks of a single voxel
  }
  g.active = static_cast<__mmask8>(g.active & ~free);
  if (!g.active) return;
  const __mmask8 a = g.active;
  __mmask8 kx = static_cast<__mmask8>(_mm512_mask_cmp_pd_mask(a, g.tx, g.ty, _CMP_LT_OQ) &
                                            _mm512_mask_cmp_pd_mask(a, g.tx, g.tz, _CMP_LT_OQ));
  __mmask8 ky = static_cast<__mmask8>(_mm512_mask_cmp_pd_mask(a, g.ty, g.tx, _CMP_LT_OQ) &
                                            _mm512_mask_cmp_pd_mask(a, g.ty, g.tz, _CMP_LT_OQ));
  __mmask8 kz = static_cast<__mmask8>(_mm512_mask_cmp_pd_mask(a, g.tz, g.tx, _CMP_LT_OQ) &
                                            _mm512_mask_cmp_pd_mask(a, g.tz, g.ty, _CMP_LT_OQ));
  const __mmask8 tie = static_cast<__mmask8>(a & ~(kx | ky | kz));
  if (__builtin_expect(tie != 0, 0)) {
    const __m512d m = _mm512_min_pd(g.tx, _mm512_min_pd(g.ty, g.tz));
    const __mmask8 bx = _mm512_mask_cmp_pd_mask(tie, g.tx, m, _CMP_EQ_OQ);
    const __mmask8 by = _mm512_mask_cmp_pd_mask(tie, g.ty, m, _CMP_EQ_OQ);
    const __mmask8 bz = _mm512_mask_cmp_pd_mask(tie, g.tz, m, _CMP_EQ_OQ);
    const __m512i zero = _mm512_setzero_si512();
    const __mmask8 ux = _mm512_mask_cmpgt_epi64_mask(bx, g.ix, zero), uy = _mm512_mask_cmpgt_epi64_mask(by, g.iy, zero),
                   uz = _mm512_mask_cmpgt_epi64_mask(bz, g.iz, zero);
    const __mmask8 up = static_cast<__mmask8>(ux | uy | uz);
    const __mmask8 down = static_cast<__mmask8>((bx & ~ux) | (by & ~uy) | (bz & ~uz));
    const __mmask8 mixed = static_cast<__mmask8>(up & down);
    if (mixed) {  // the voxel after the up steps, before the down steps
      __m512i mid = _mm512_mask_add_epi64(g.idx, ux, g.idx, g.ix);
      mid = _mm512_mask_add_epi64(mid, uy, mid, g.iy);
      mid = _mm512_mask_add_epi64(mid, uz, mid, g.iz);
      alignas(64) std::int64_t lane[8];
      _mm512_store_si512(reinterpret_cast<__m512i*>(lane), mid);
      for (int l = 0; l < 8; ++l)
        if ((mixed >> l) & 1) markPassed(marks, lane[l]);
    }
    extra += __builtin_popcount(tie) + __builtin_popcount(mixed) - __builtin_popcount(bx) - __builtin_popcount(by) -
             __builtin_popcount(bz);
    kx = static_cast<__mmask8>(kx | bx), ky = static_cast<__mmask8>(ky | by), kz = static_cast<__mmask8>(kz | bz);
  }
  const __m512d inf = _mm512_set1_pd(kInf);
  const __mmask8 lx = _mm512_mask_cmpeq_epi64_mask(kx, g.nx, one);  // last step on this axis
  const __mmask8 ly = _mm512_mask_cmpeq_epi64_mask(ky, g.ny, one);
  const __mmask8 lz = _mm512_mask_cmpeq_epi64_mask(kz, g.nz, one);
  g.idx = _mm512_mask_add_epi64(g.idx, kx, g.idx, g.ix);
  g.idx = _mm512_mask_add_epi64(g.idx, ky, g.idx, g.iy);
  g.idx = _mm512_mask_add_epi64(g.idx, kz, g.idx, g.iz);
  g.nx = _mm512_mask_sub_epi64(g.nx, kx, g.nx, one);
  g.ny = _mm512_mask_sub_epi64(g.ny, ky, g.ny, one);
  g.nz = _mm512_mask_sub_epi64(g.nz, kz, g.nz, one);
  g.tx = _mm512_mask_mov_pd(_mm512_mask_add_pd(g.tx, kx, g.tx, g.dtx), lx, inf);
  g.ty = _mm512_mask_mov_pd(_mm512_mask_add_pd(g.ty, ky, g.ty, g.dty), ly, inf);
  g.tz = _mm512_mask_mov_pd(_mm512_mask_add_pd(g.tz, kz, g.tz, g.dtz), lz, inf);
  markLanes(marks, g.idx);
}

/// 16 walks side by side in two groups of 8 AVX-512 lanes (two groups hide the latency of one
/// step), refilled from the chunk as lanes finish. Returns the visits beyond 1 + remaining of all
/// walks.
__attribute__((target("avx512f"))) std::int64_t walkLanes(const WalkSoA& s, std::uint8_t* marks,
                                                          std::int64_t sentinel) {
  Lanes a, b;
  resetLanes(a, sentinel);
  resetLanes(b, sentinel);
  std::size_t next = 0;
  std::int64_t extra = 0;
  do {
    stepLanes(a, s, next, marks, extra);
    stepLanes(b, s, next, marks, extra);
  } while (a.active | b.active);
  return extra;
}

__attribute__((target("avx512f"))) void walkChunkAvx512(Scratch& sc, const Eigen::Vector3i& dims,
                                                        std::uint8_t* marks, std::int64_t sentinel, ChunkStats& st) {
  sc.soa.reset(sc.segs.n);
  const std::size_t n8 = sc.segs.n / 8 * 8;
  for (std::size_t b = 0; b < n8; b += 8) prepareLanes(sc.segs, b, dims, sc.soa, st);
  prepareTail(sc, n8, dims, st);
  st.visits += walkLanes(sc.soa, marks, sentinel);
}
#pragma GCC diagnostic pop
#endif

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define RANGENAV_VOXEL_AVX2 1

/// An integer-valued double of magnitude below 2^51 as an int64, per lane (exact).
__attribute__((target("avx2"), always_inline)) inline __m256i exactToInt64(__m256d x) {
  const __m256d bias = _mm256_set1_pd(6755399441055744.0);  // 1.5 * 2^52
  return _mm256_sub_epi64(_mm256_castpd_si256(_mm256_add_pd(x, bias)), _mm256_castpd_si256(bias));
}
__attribute__((target("avx2"), always_inline)) inline double hsum4(__m256d x) {
  const __m128d s = _mm_add_pd(_mm256_castpd256_pd128(x), _mm256_extractf128_pd(x, 1));
  return _mm_cvtsd_f64(_mm_add_sd(s, _mm_unpackhi_pd(s, s)));
}
__attribute__((target("avx2"), always_inline)) inline double hmin4(__m256d x) {
  const __m128d s = _mm_min_pd(_mm256_castpd256_pd128(x), _mm256_extractf128_pd(x, 1));
  return _mm_cvtsd_f64(_mm_min_sd(s, _mm_unpackhi_pd(s, s)));
}
__attribute__((target("avx2"), always_inline)) inline double hmax4(__m256d x) {
  const __m128d s = _mm_max_pd(_mm256_castpd256_pd128(x), _mm256_extractf128_pd(x, 1));
  return _mm_cvtsd_f64(_mm_max_sd(s, _mm_unpackhi_pd(s, s)));
}

/// GridWalk::init of segments b .. b+3 in AVX2 lanes: the same double operations in the same
/// order (no FMA: the target has none, so nothing is contracted); appends the walks of the
/// segments that touch the box to `out` and counts them in `st`.
__attribute__((target("avx2"))) void prepareLanesAvx2(const Segments& s, std::size_t b, const Eigen::Vector3i& dims,
                                                     WalkSoA& out, ChunkStats& st) {
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0), inf = _mm256_set1_pd(kInf);
  const __m256d all = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
  __m256d q0[3], q1[3], d[3];
  __m256d ok = all;
  for (int a = 0; a < 3; ++a) {
    q0[a] = _mm256_loadu_pd(s.c[a].data() + b);
    q1[a] = _mm256_loadu_pd(s.c[a + 3].data() + b);
    // finite: x - x == 0 fails for inf and NaN
    ok = _mm256_and_pd(ok, _mm256_cmp_pd(_mm256_sub_pd(q0[a], q0[a]), zero, _CMP_EQ_OQ));
    ok = _mm256_and_pd(ok, _mm256_cmp_pd(_mm256_sub_pd(q1[a], q1[a]), zero, _CMP_EQ_OQ));
    d[a] = _mm256_sub_pd(q1[a], q0[a]);
  }
  __m256d t0 = zero, t1 = one;
  for (int a = 0; a < 3; ++a) {
    const __m256d na = _mm256_set1_pd(static_cast<double>(dims[a]));
    const __m256d flat = _mm256_cmp_pd(d[a], zero, _CMP_EQ_OQ);
    // a flat axis must start inside [0, n)
    const __m256d out_flat =
        _mm256_and_pd(flat, _mm256_or_pd(_mm256_cmp_pd(q0[a], zero, _CMP_LT_OQ), _mm256_cmp_pd(q0[a], na, _CMP_GE_OQ)));
    ok = _mm256_andnot_pd(out_flat, ok);
    const __m256d ta0 = _mm256_div_pd(_mm256_sub_pd(zero, q0[a]), d[a]);
    const __m256d tb0 = _mm256_div_pd(_mm256_sub_pd(na, q0[a]), d[a]);
    const __m256d sw = _mm256_cmp_pd(ta0, tb0, _CMP_GT_OQ);
    const __m256d ta = _mm256_blendv_pd(ta0, tb0, sw), tb = _mm256_blendv_pd(tb0, ta0, sw);
    t0 = _mm256_blendv_pd(t0, ta, _mm256_andnot_pd(flat, _mm256_cmp_pd(t0, ta, _CMP_LT_OQ)));  // max
    t1 = _mm256_blendv_pd(t1, tb, _mm256_andnot_pd(flat, _mm256_cmp_pd(tb, t1, _CMP_LT_OQ)));  // min
  }
  ok = _mm256_andnot_pd(_mm256_cmp_pd(t0, t1, _CMP_GT_OQ), ok);
  const int okm = _mm256_movemask_pd(ok);
  st.outside_box += static_cast<std::size_t>(4 - __builtin_popcount(static_cast<unsigned>(okm)));
  if (!okm) return;
  const __m256d t0z = _mm256_cmp_pd(t0, zero, _CMP_EQ_OQ), t1o = _mm256_cmp_pd(t1, one, _CMP_EQ_OQ);
  alignas(32) double v[3][4], e[3][4], stp[3][4], left[3][4], tm[3][4], td[3][4];
  for (int a = 0; a < 3; ++a) {
    const __m256d qs = _mm256_blendv_pd(_mm256_add_pd(q0[a], _mm256_mul_pd(t0, d[a])), q0[a], t0z);
    const __m256d qe = _mm256_blendv_pd(_mm256_add_pd(q0[a], _mm256_mul_pd(t1, d[a])), q1[a], t1o);
    const __m256d hi = _mm256_set1_pd(static_cast<double>(dims[a] - 1));
    // clamp(floor(q), 0, n - 1), in doubles (exact for these small integers)
    const __m256d vs = _mm256_min_pd(_mm256_max_pd(_mm256_round_pd(qs, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC), zero), hi);
    const __m256d ve = _mm256_min_pd(_mm256_max_pd(_mm256_round_pd(qe, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC), zero), hi);
    const __m256d up = _mm256_cmp_pd(d[a], zero, _CMP_GT_OQ), down = _mm256_cmp_pd(d[a], zero, _CMP_LT_OQ);
    const __m256d sgn = _mm256_or_pd(_mm256_and_pd(up, one), _mm256_and_pd(down, _mm256_set1_pd(-1.0)));
    const __m256d l = _mm256_or_pd(_mm256_and_pd(up, _mm256_sub_pd(ve, vs)), _mm256_and_pd(down, _mm256_sub_pd(vs, ve)));
    const __m256d moves = _mm256_cmp_pd(l, zero, _CMP_GT_OQ);  // also false for flat axes (l = 0)
    const __m256d face = _mm256_add_pd(vs, _mm256_and_pd(up, one));
    const __m256d absd = _mm256_andnot_pd(_mm256_set1_pd(-0.0), d[a]);
    _mm256_store_pd(v[a], vs);
    _mm256_store_pd(e[a], ve);
    _mm256_store_pd(stp[a], sgn);
    _mm256_store_pd(left[a], _mm256_and_pd(moves, l));
    _mm256_store_pd(tm[a], _mm256_blendv_pd(inf, _mm256_div_pd(_mm256_sub_pd(face, q0[a]), d[a]), moves));
    _mm256_store_pd(td[a], _mm256_blendv_pd(inf, _mm256_div_pd(one, absd), moves));
  }
  const std::int64_t stride1 = dims[0], stride2 = static_cast<std::int64_t>(dims[0]) * dims[1];
  if (okm == 0xF && stride2 * dims[2] < (std::int64_t{1} << 50)) {
    // All 4 lanes touch the box (the common case): whole-vector stores; the integers are exact in
    // doubles here (below 2^50) and converted with the 1.5 * 2^52 bias.
    const std::size_t n = out.n;
    const __m256d s1 = _mm256_set1_pd(static_cast<double>(stride1)), s2 = _mm256_set1_pd(static_cast<double>(stride2));
    __m256d vv[3], sv[3], lv[3];
    for (int a = 0; a < 3; ++a) {
      vv[a] = _mm256_load_pd(v[a]), sv[a] = _mm256_load_pd(stp[a]), lv[a] = _mm256_load_pd(left[a]);
      _mm256_storeu_pd((a == 0 ? out.tx : a == 1 ? out.ty : out.tz).data() + n, _mm256_load_pd(tm[a]));
      _mm256_storeu_pd((a == 0 ? out.dtx : a == 1 ? out.dty : out.dtz).data() + n, _mm256_load_pd(td[a]));
    }
    const __m256d idx = _mm256_add_pd(vv[0], _mm256_add_pd(_mm256_mul_pd(s1, vv[1]), _mm256_mul_pd(s2, vv[2])));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out.idx.data() + n), exactToInt64(idx));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out.ix.data() + n), exactToInt64(sv[0]));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out.iy.data() + n), exactToInt64(_mm256_mul_pd(sv[1], s1)));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out.iz.data() + n), exactToInt64(_mm256_mul_pd(sv[2], s2)));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out.nx.data() + n), exactToInt64(lv[0]));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out.ny.data() + n), exactToInt64(lv[1]));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out.nz.data() + n), exactToInt64(lv[2]));
    out.n = n + 4;
    const __m256d steps = _mm256_add_pd(lv[0], _mm256_add_pd(lv[1], lv[2]));
    st.visits += 4 + static_cast<std::int64_t>(hsum4(steps));
    for (int a = 0; a < 3; ++a) {
      const __m256d end = _mm256_add_pd(vv[a], _mm256_mul_pd(sv[a], lv[a]));
      st.lo[a] = std::min(st.lo[a], static_cast<int>(hmin4(_mm256_min_pd(vv[a], end))));
      st.hi[a] = std::max(st.hi[a], static_cast<int>(hmax4(_mm256_max_pd(vv[a], end))));
    }
    return;
  }
  for (int l = 0; l < 4; ++l) {
    if (!((okm >> l) & 1)) continue;
    const std::size_t n = out.n;
    int vi[3], li[3], si[3];
    for (int a = 0; a < 3; ++a) {
      vi[a] = static_cast<int>(v[a][l]);
      li[a] = static_cast<int>(left[a][l]);
      si[a] = static_cast<int>(stp[a][l]);
    }
    out.tx[n] = tm[0][l], out.ty[n] = tm[1][l], out.tz[n] = tm[2][l];
    out.dtx[n] = td[0][l], out.dty[n] = td[1][l], out.dtz[n] = td[2][l];
    out.idx[n] = vi[0] + stride1 * vi[1] + stride2 * vi[2];
    out.ix[n] = si[0], out.iy[n] = si[1] * stride1, out.iz[n] = si[2] * stride2;
    out.nx[n] = li[0], out.ny[n] = li[1], out.nz[n] = li[2];
    out.n = n + 1;
    st.visits += 1 + li[0] + li[1] + li[2];
    st.grow(vi[0], vi[1], vi[2]);
    st.grow(vi[0] + si[0] * li[0], vi[1] + si[1] * li[1], vi[2] + si[2] * li[2]);
  }
  (void)e;
}

/// 4 walks in AVX2 lanes, the fields of GridWalk that change per step: crossing times, voxel
/// index, and per axis the steps left minus one (m = n - 1, so that its sign bit says "axis
/// done" and can drive blendv directly). The constant fields (dt*, i*) are read from the group's
/// LaneConst4 (L1) every step, which keeps two groups within the 16 vector registers.
struct Lanes4 {
  __m256d tx, ty, tz;
  __m256i idx, mx, my, mz;
};

struct alignas(32) LaneConst4 {
  double dtx[4], dty[4], dtz[4];
  std::int64_t ix[4], iy[4], iz[4];
};

__attribute__((target("avx2"), always_inline)) inline __m256i li(const std::vector<std::int64_t>& v, std::size_t at) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(v.data() + at));
}

/// Loads walks w .. w+3 of `s` (those at or past s.n become lanes with no walk: all crossing
/// times infinite, the spare slot as index, no increments).
__attribute__((target("avx2"), always_inline)) inline void loadGroup(const WalkSoA& s, std::size_t w,
                                                                   std::int64_t sentinel, Lanes4& g, LaneConst4& c) {
  if (w + 4 <= s.n) {
    g.tx = _mm256_loadu_pd(s.tx.data() + w), g.ty = _mm256_loadu_pd(s.ty.data() + w);
    g.tz = _mm256_loadu_pd(s.tz.data() + w);
    _mm256_store_pd(c.dtx, _mm256_loadu_pd(s.dtx.data() + w));
    _mm256_store_pd(c.dty, _mm256_loadu_pd(s.dty.data() + w));
    _mm256_store_pd(c.dtz, _mm256_loadu_pd(s.dtz.data() + w));
    g.idx = li(s.idx, w);
    _mm256_store_si256(reinterpret_cast<__m256i*>(c.ix), li(s.ix, w));
    _mm256_store_si256(reinterpret_cast<__m256i*>(c.iy), li(s.iy, w));
    _mm256_store_si256(reinterpret_cast<__m256i*>(c.iz), li(s.iz, w));
    const __m256i one = _mm256_set1_epi64x(1);
    g.mx = _mm256_sub_epi64(li(s.nx, w), one), g.my = _mm256_sub_epi64(li(s.ny, w), one);
    g.mz = _mm256_sub_epi64(li(s.nz, w), one);
    return;
  }
  alignas(32) double t[3][4];
  alignas(32) std::int64_t idx[4], m[3][4];
  for (int l = 0; l < 4; ++l) {
    const std::size_t i = w + static_cast<std::size_t>(l);
    const bool ok = i < s.n;
    t[0][l] = ok ? s.tx[i] : kInf, t[1][l] = ok ? s.ty[i] : kInf, t[2][l] = ok ? s.tz[i] : kInf;
    c.dtx[l] = ok ? s.dtx[i] : kInf, c.dty[l] = ok ? s.dty[i] : kInf, c.dtz[l] = ok ? s.dtz[i] : kInf;
    idx[l] = ok ? s.idx[i] : sentinel;
    c.ix[l] = ok ? s.ix[i] : 0, c.iy[l] = ok ? s.iy[i] : 0, c.iz[l] = ok ? s.iz[i] : 0;
    m[0][l] = ok ? s.nx[i] - 1 : -1, m[1][l] = ok ? s.ny[i] - 1 : -1, m[2][l] = ok ? s.nz[i] - 1 : -1;
  }
  g.tx = _mm256_load_pd(t[0]), g.ty = _mm256_load_pd(t[1]), g.tz = _mm256_load_pd(t[2]);
  g.idx = _mm256_load_si256(reinterpret_cast<const __m256i*>(idx));
  g.mx = _mm256_load_si256(reinterpret_cast<const __m256i*>(m[0]));
  g.my = _mm256_load_si256(reinterpret_cast<const __m256i*>(m[1]));
  g.mz = _mm256_load_si256(reinterpret_cast<const __m256i*>(m[2]));
}

__attribute__((target("avx2"), always_inline)) inline void markLanes4(std::uint8_t* marks, __m256i idx) {
  const __m128i lo = _mm256_castsi256_si128(idx), hi = _mm256_extracti128_si256(idx, 1);
  markPassed(marks, _mm_cvtsi128_si64(lo));
  markPassed(marks, _mm_extract_epi64(lo, 1));
  markPassed(marks, _mm_cvtsi128_si64(hi));
  markPassed(marks, _mm_extract_epi64(hi, 1));
}

/// One step in every lane with the arithmetic of GridWalk::step: every axis whose crossing time
/// equals the minimum steps (one axis unless at an edge or corner); a lane that steps up on some
/// axes and down on others also marks the voxel owning the crossing point (GridWalk::tieStep).
/// A lane whose walk ended (all crossing times infinite) takes no step and marks its last voxel
/// again.
__attribute__((target("avx2"), always_inline)) inline void stepLanes4(Lanes4& g, const LaneConst4& c,
                                                                   std::uint8_t* marks, std::int64_t& extra) {
  const __m256d inf = _mm256_set1_pd(kInf);
  const __m256i ix = _mm256_load_si256(reinterpret_cast<const __m256i*>(c.ix));
  const __m256i iy = _mm256_load_si256(reinterpret_cast<const __m256i*>(c.iy));
  const __m256i iz = _mm256_load_si256(reinterpret_cast<const __m256i*>(c.iz));
  // The minimum includes a finite stand-in for "no step left": a lane whose walk ended has all
  // crossing times infinite, so none of its axes equals the minimum and it does not move.
  const __m256d mn = _mm256_min_pd(_mm256_min_pd(g.tx, g.ty), _mm256_min_pd(g.tz, _mm256_set1_pd(kEnded)));
  const __m256i kx = _mm256_castpd_si256(_mm256_cmp_pd(g.tx, mn, _CMP_EQ_OQ));
  const __m256i ky = _mm256_castpd_si256(_mm256_cmp_pd(g.ty, mn, _CMP_EQ_OQ));
  const __m256i kz = _mm256_castpd_si256(_mm256_cmp_pd(g.tz, mn, _CMP_EQ_OQ));
  // the masks are -1 where the axis steps: more than one axis (sum < -1) is a tie
  const __m256i ksum = _mm256_add_epi64(kx, _mm256_add_epi64(ky, kz));
  const int tiem = _mm256_movemask_pd(_mm256_castsi256_pd(_mm256_cmpgt_epi64(_mm256_set1_epi64x(-1), ksum)));
  if (__builtin_expect(tiem != 0, 0)) {
    const __m256i izero = _mm256_setzero_si256();
    const __m256i tie = _mm256_cmpgt_epi64(_mm256_set1_epi64x(-1), ksum);
    const __m256i bx = _mm256_and_si256(kx, tie), by = _mm256_and_si256(ky, tie), bz = _mm256_and_si256(kz, tie);
    const __m256i ux = _mm256_and_si256(bx, _mm256_cmpgt_epi64(ix, izero));
    const __m256i uy = _mm256_and_si256(by, _mm256_cmpgt_epi64(iy, izero));
    const __m256i uz = _mm256_and_si256(bz, _mm256_cmpgt_epi64(iz, izero));
    const __m256i up = _mm256_or_si256(ux, _mm256_or_si256(uy, uz));
    const __m256i down = _mm256_or_si256(_mm256_andnot_si256(ux, bx),
                                         _mm256_or_si256(_mm256_andnot_si256(uy, by), _mm256_andnot_si256(uz, bz)));
    const int mixed = _mm256_movemask_pd(_mm256_castsi256_pd(_mm256_and_si256(up, down)));
    if (mixed) {  // the voxel after the up steps, before the down steps
      const __m256i mid = _mm256_add_epi64(
          g.idx, _mm256_add_epi64(_mm256_and_si256(ux, ix),
                                  _mm256_add_epi64(_mm256_and_si256(uy, iy), _mm256_and_si256(uz, iz))));
      alignas(32) std::int64_t lane[4];
      _mm256_store_si256(reinterpret_cast<__m256i*>(lane), mid);
      for (int l = 0; l < 4; ++l)
        if ((mixed >> l) & 1) markPassed(marks, lane[l]);
    }
    extra += __builtin_popcount(static_cast<unsigned>(tiem)) + __builtin_popcount(static_cast<unsigned>(mixed)) -
             __builtin_popcount(static_cast<unsigned>(_mm256_movemask_pd(_mm256_castsi256_pd(bx)))) -
             __builtin_popcount(static_cast<unsigned>(_mm256_movemask_pd(_mm256_castsi256_pd(by)))) -
             __builtin_popcount(static_cast<unsigned>(_mm256_movemask_pd(_mm256_castsi256_pd(bz))));
  }
  g.idx = _mm256_add_epi64(g.idx, _mm256_add_epi64(_mm256_and_si256(kx, ix),
                                                   _mm256_add_epi64(_mm256_and_si256(ky, iy), _mm256_and_si256(kz, iz))));
  g.mx = _mm256_add_epi64(g.mx, kx);
  g.my = _mm256_add_epi64(g.my, ky);
  g.mz = _mm256_add_epi64(g.mz, kz);
  // the step's new crossing time; infinity once the axis has no step left (m < 0)
  g.tx = _mm256_blendv_pd(_mm256_blendv_pd(g.tx, _mm256_add_pd(g.tx, _mm256_load_pd(c.dtx)), _mm256_castsi256_pd(kx)),
                          inf, _mm256_castsi256_pd(g.mx));
  g.ty = _mm256_blendv_pd(_mm256_blendv_pd(g.ty, _mm256_add_pd(g.ty, _mm256_load_pd(c.dty)), _mm256_castsi256_pd(ky)),
                          inf, _mm256_castsi256_pd(g.my));
  g.tz = _mm256_blendv_pd(_mm256_blendv_pd(g.tz, _mm256_add_pd(g.tz, _mm256_load_pd(c.dtz)), _mm256_castsi256_pd(kz)),
                          inf, _mm256_castsi256_pd(g.mz));
  markLanes4(marks, g.idx);
}

/// The walks of a chunk 8 at a time, in two groups of 4 AVX2 lanes (two groups hide the latency
/// of one step). Consecutive beams of a scan have similar lengths, so each group of 8 runs for
/// the most steps any of its walks has left (ties only shorten a walk), with no refill and a
/// loop count known in advance; walks that end first idle. Returns the visits beyond
/// 1 + remaining of all walks.
__attribute__((target("avx2"))) std::int64_t walkLanesAvx2(const WalkSoA& s, std::uint8_t* marks,
                                                          std::int64_t sentinel) {
  std::int64_t extra = 0;
  LaneConst4 ca, cb;
  Lanes4 a, b;
  for (std::size_t w = 0; w < s.n; w += 8) {
    const std::size_t w1 = std::min(s.n, w + 8);
    std::int64_t steps = 0;
    for (std::size_t i = w; i < w1; ++i) {
      markPassed(marks, s.idx[i]);  // the first voxel
      steps = std::max(steps, s.nx[i] + s.ny[i] + s.nz[i]);
    }
    if (steps == 0) continue;
    loadGroup(s, w, sentinel, a, ca);
    loadGroup(s, w + 4, sentinel, b, cb);
    for (std::int64_t k = 0; k < steps; ++k) {
      stepLanes4(a, ca, marks, extra);
      stepLanes4(b, cb, marks, extra);
    }
  }
  return extra;
}

__attribute__((target("avx2"))) void walkChunkAvx2(Scratch& sc, const Eigen::Vector3i& dims, std::uint8_t* marks,
                                                   std::int64_t sentinel, ChunkStats& st) {
  sc.soa.reset(sc.segs.n);
  const std::size_t n4 = sc.segs.n / 4 * 4;
  for (std::size_t b = 0; b < n4; b += 4) prepareLanesAvx2(sc.segs, b, dims, sc.soa, st);
  prepareTail(sc, n4, dims, st);
  st.visits += walkLanesAvx2(sc.soa, marks, sentinel);
}
#endif

// ---- Discretized mode: grouping the beams by endpoint voxel ------------------------------------

/// The grid as the grouping pass sees it.
struct GroupGrid {
  double org[3];      ///< [m] grid origin
  double inv;         ///< [1/m] 1 / resolution
  double n[3];        ///< voxels per axis
  int m[3];           ///< voxels per axis - 1
  std::int64_t sx, sxy;  ///< index strides of j and k
  /// The float shortcut of groupLanesAvx2: origin and 1 / resolution in float, and per axis
  /// 0.5 - eps, where eps bounds the difference between the float and the double grid
  /// coordinate of a point in the box (see floatGroupBounds); fast = false: no shortcut.
  float orgf[3], invf, half_less_eps[3];
  bool fast = false;
};

/// Fills the float shortcut of g (org, inv, n set). The float coordinate of axis a,
/// qf = fl32(fl32(x - fl32(org)) * fl32(inv)) for a float x, differs from voxelKey's double
/// qd = fl64(fl64(x - org) * inv) by at most u * (S + 2|Q| + |qf|) (1 + O(u)) + 2^-52 |Q|, where
/// u = 2^-24, S = |org| * inv and Q = (x - org) * inv exactly: the rounding of org (u |org|),
/// of the subtraction (u |x - org|), of inv (u |Q|) and of the product (u |qf|). For a point
/// whose float floors lie in the box, |qf|, |Q| <= n + 1, so eps = 2^-21 (S + 3n + 4) has a
/// margin of 8. If qf lies further than eps from every integer, floor(qd) = floor(qf).
inline void floatGroupBounds(GroupGrid& g) {
  g.fast = true;
  for (int a = 0; a < 3; ++a) {
    g.orgf[a] = static_cast<float>(g.org[a]);
    const double eps = std::ldexp(std::abs(g.org[a]) * g.inv + 3.0 * g.n[a] + 4.0, -21);
    g.half_less_eps[a] = static_cast<float>(0.5 - eps);
    if (!(eps < 0.25)) g.fast = false;  // huge grids or origins: the exact lanes only
  }
  g.invf = static_cast<float>(g.inv);
  if (!std::isfinite(g.invf) || !(g.invf > 0.0f)) g.fast = false;
}

constexpr std::int64_t kNoPoint = -1;  ///< grouping key: point or origin not finite (skipped)
constexpr std::int64_t kOutside = -2;  ///< grouping key: point outside the box (a ray of its own)

/// What the grouping pass hands on: the beams, in index order, whose key differs from the key
/// of the beam just before them (kNoPoint counts as a key), or that end outside the box, with
/// their keys. A beam left out ends in the voxel of the beam before it, whose ray, if it needed
/// one, has been listed already: that beam is valid and in the box, and either it is listed or,
/// by the same argument, so is an earlier beam of the same voxel. kNoPoint beams are counted
/// and never listed.
struct GroupList {
  std::size_t* idx = nullptr;    ///< beam indices (room for all beams and 8 more)
  std::int64_t* key = nullptr;   ///< their keys: linear voxel index, or kOutside (the same room)
  std::size_t n = 0;             ///< entries
  std::size_t invalid = 0;       ///< beams with kNoPoint
  std::int64_t prev = kNoPoint;  ///< key of the last beam seen
  /// Organized clouds (groupLanesAvx2): row length, 0 for none, and room for cols + beams + 8
  /// keys; a beam whose key equals the key of the beam one row before it is not listed either.
  std::size_t cols = 0;
  std::int32_t* row_keys = nullptr;
  /// Beam b with key k, after beam b - 1 (no branch on the outcome: about half of the beams of
  /// a scan at 10 cm start a new voxel, at random).
  void see(std::size_t b, std::int64_t k) {
    const bool no = k == kNoPoint;
    invalid += no ? 1 : 0;
    idx[n] = b, key[n] = k;  // overwritten by the next listed beam unless listed
    n += (!no && (k != prev || k == kOutside)) ? 1 : 0;
    prev = k;
  }
};

/// The key of a point [m]: the linear index of its voxel, or kOutside. The operations of the
/// lane version (groupLanesAvx2) give the same integers.
__attribute__((always_inline)) inline std::int64_t voxelKey(const GroupGrid& g, const Eigen::Vector3d& p) {
  const double qx = (p.x() - g.org[0]) * g.inv, qy = (p.y() - g.org[1]) * g.inv, qz = (p.z() - g.org[2]) * g.inv;
  if (!(qx >= 0.0 && qy >= 0.0 && qz >= 0.0 && qx < g.n[0] && qy < g.n[1] && qz < g.n[2])) return kOutside;
  return std::min(static_cast<int>(qx), g.m[0]) + g.sx * std::min(static_cast<int>(qy), g.m[1]) +
         g.sxy * std::min(static_cast<int>(qz), g.m[2]);
}

/// Groups beams [b0, b1) one by one: point_at(b, p) as insertImpl's, origin_ok(b) whether the
/// beam's origin is finite.
template <class PointAt, class OriginOk>
__attribute__((always_inline)) inline void groupScalar(std::size_t b0, std::size_t b1, PointAt&& point_at,
                                                       OriginOk&& origin_ok, const GroupGrid& g, GroupList& out) {
  for (std::size_t b = b0; b < b1; ++b) {
    Eigen::Vector3d p;
    out.see(b, point_at(b, p) && origin_ok(b) ? voxelKey(g, p) : kNoPoint);
  }
}

#ifdef RANGENAV_VOXEL_AVX2
/// For each 4-bit lane mask, the byte shuffle (pshufb) that packs the 32-bit lanes of the mask
/// to the front, in order.
struct PackLanes {
  alignas(16) std::int8_t p[16][16];
  constexpr PackLanes() : p{} {
    for (int m = 0; m < 16; ++m) {
      int o = 0;
      for (int l = 0; l < 4; ++l)
        if ((m >> l) & 1) {
          for (int byte = 0; byte < 4; ++byte) p[m][4 * o + byte] = static_cast<std::int8_t>(4 * l + byte);
          ++o;
        }
      for (; o < 4; ++o)
        for (int byte = 0; byte < 4; ++byte) p[m][4 * o + byte] = static_cast<std::int8_t>(0x80);  // zero
    }
  }
};
constexpr PackLanes kPackLanes{};

/// For each 8-bit lane mask, the vpermd indices that pack the 32-bit lanes of the mask to the
/// front, in order.
struct PackLanes8 {
  alignas(32) std::int32_t p[256][8];
  constexpr PackLanes8() : p{} {
    for (int m = 0; m < 256; ++m) {
      int o = 0;
      for (int l = 0; l < 8; ++l)
        if ((m >> l) & 1) p[m][o++] = l;
      for (; o < 8; ++o) p[m][o] = 0;
    }
  }
};
constexpr PackLanes8 kPackLanes8{};
constexpr std::size_t kGroupPrefetch = 2048;  ///< [bytes] read-ahead of the grouping pass

/// groupScalar of the beams [0, n / 4 * 4) of a cloud in the world frame, 4 per step in AVX2
/// lanes: `origins` (3 doubles per beam, or null for one finite origin for all). The grid
/// coordinates are voxelKey's double operations (subtraction, then multiplication); their
/// floors are converted to int32 (exact), and the box test runs on those (0 <= floor(q) < n
/// exactly when 0 <= q < n; NaN and out-of-range values convert to INT32_MIN, outside), so the
/// keys are voxelKey's. Requires voxels + 2 <= INT32_MAX and n <= INT32_MAX (groupInLanes). The
/// beams to list (key unlike the previous one) come from one comparison of the lanes with the
/// lanes shifted by one, and are packed with a shuffle and stored without a branch. Returns the
/// beams done.
__attribute__((target("avx2"))) std::size_t groupLanesAvx2(const CloudPoint* pts, const double* origins,
                                                          std::size_t n, const GroupGrid& g, GroupList& out) {
  const __m256d zero = _mm256_setzero_pd();
  const __m256d o0 = _mm256_set1_pd(g.org[0]), o1 = _mm256_set1_pd(g.org[1]), o2 = _mm256_set1_pd(g.org[2]);
  const __m256d inv = _mm256_set1_pd(g.inv);
  const __m128i m0 = _mm_set1_epi32(g.m[0]), m1 = _mm_set1_epi32(g.m[1]), m2 = _mm_set1_epi32(g.m[2]);
  const __m128i sx = _mm_set1_epi32(static_cast<int>(g.sx)), sxy = _mm_set1_epi32(static_cast<int>(g.sxy));
  const __m128i no_point = _mm_set1_epi32(static_cast<int>(kNoPoint));
  const __m128i outside = _mm_set1_epi32(static_cast<int>(kOutside));
  const __m128i lane_bit = _mm_setr_epi32(1, 2, 4, 8);
  const __m128i four = _mm_set1_epi32(4);
  const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
  const __m128 flt_max = _mm_set1_ps(std::numeric_limits<float>::max());
  __m128i beam = _mm_setr_epi32(0, 1, 2, 3);  // the beam index of each lane
  __m128i prev = _mm_set1_epi32(static_cast<int>(out.prev));
  std::size_t* const idx = out.idx;
  std::int64_t* const keys = out.key;
  std::size_t na = out.n, invalid = out.invalid;
  const std::size_t n4 = n / 4 * 4;
  // rk[cols + b] is the key of beam b, rk[b] the key of the beam one row before (kNoPoint for
  // the first row: a key of the box never equals it, and kNoPoint beams are never listed)
  std::int32_t* const rk = out.cols > 0 ? out.row_keys : nullptr;
  if (rk) std::fill(rk, rk + out.cols, static_cast<std::int32_t>(kNoPoint));
  const bool fast = g.fast && !origins;
  const __m256 of0 = _mm256_set1_ps(g.orgf[0]), of1 = _mm256_set1_ps(g.orgf[1]), of2 = _mm256_set1_ps(g.orgf[2]);
  const __m256 invf = _mm256_set1_ps(g.invf), half = _mm256_set1_ps(0.5f);
  const __m256 h0 = _mm256_set1_ps(g.half_less_eps[0]), h1 = _mm256_set1_ps(g.half_less_eps[1]),
               h2 = _mm256_set1_ps(g.half_less_eps[2]);
  const __m256i wm0 = _mm256_set1_epi32(g.m[0]), wm1 = _mm256_set1_epi32(g.m[1]), wm2 = _mm256_set1_epi32(g.m[2]);
  const __m256i wsx = _mm256_set1_epi32(static_cast<int>(g.sx)), wsxy = _mm256_set1_epi32(static_cast<int>(g.sxy));
  const __m256i lanes8 = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7), rot8 = _mm256_setr_epi32(7, 0, 1, 2, 3, 4, 5, 6);
  const __m256 abs8 = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
  for (std::size_t b = 0; b < n4; b += 4) {
    _mm_prefetch(reinterpret_cast<const char*>(pts + b) + kGroupPrefetch, _MM_HINT_T0);  // one line per step
    if (fast && b % 8 == 0 && b + 8 <= n4) {
      // The float shortcut for 8 beams: taken when all 8 points lie in the box, each
      // coordinate further than eps from a voxel face (floatGroupBounds), so that the float
      // floors are the double ones; otherwise the exact lanes below take the 8 beams.
      _mm_prefetch(reinterpret_cast<const char*>(pts + b) + kGroupPrefetch + 64, _MM_HINT_T0);
      const float* f = &pts[b].x;
      // points l and l + 4 in the two halves
      const __m256 a0 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(f)), _mm_loadu_ps(f + 16), 1);
      const __m256 a1 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(f + 4)), _mm_loadu_ps(f + 20), 1);
      const __m256 a2 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(f + 8)), _mm_loadu_ps(f + 24), 1);
      const __m256 a3 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(f + 12)), _mm_loadu_ps(f + 28), 1);
      const __m256 t0 = _mm256_unpacklo_ps(a0, a1), t1 = _mm256_unpacklo_ps(a2, a3);
      const __m256 t2 = _mm256_unpackhi_ps(a0, a1), t3 = _mm256_unpackhi_ps(a2, a3);
      const __m256 x = _mm256_castpd_ps(_mm256_unpacklo_pd(_mm256_castps_pd(t0), _mm256_castps_pd(t1)));
      const __m256 y = _mm256_castpd_ps(_mm256_unpackhi_pd(_mm256_castps_pd(t0), _mm256_castps_pd(t1)));
      const __m256 z = _mm256_castpd_ps(_mm256_unpacklo_pd(_mm256_castps_pd(t2), _mm256_castps_pd(t3)));
      const __m256 qx = _mm256_mul_ps(_mm256_sub_ps(x, of0), invf);
      const __m256 qy = _mm256_mul_ps(_mm256_sub_ps(y, of1), invf);
      const __m256 qz = _mm256_mul_ps(_mm256_sub_ps(z, of2), invf);
      const __m256 fx = _mm256_floor_ps(qx), fy = _mm256_floor_ps(qy), fz = _mm256_floor_ps(qz);
      // |q - floor(q) - 0.5| < 0.5 - eps: further than eps from both faces (false for NaN)
      const __m256 safe = _mm256_and_ps(
          _mm256_and_ps(_mm256_cmp_ps(_mm256_and_ps(_mm256_sub_ps(_mm256_sub_ps(qx, fx), half), abs8), h0, _CMP_LT_OQ),
                        _mm256_cmp_ps(_mm256_and_ps(_mm256_sub_ps(_mm256_sub_ps(qy, fy), half), abs8), h1, _CMP_LT_OQ)),
          _mm256_cmp_ps(_mm256_and_ps(_mm256_sub_ps(_mm256_sub_ps(qz, fz), half), abs8), h2, _CMP_LT_OQ));
      const __m256i kx = _mm256_cvttps_epi32(fx), ky = _mm256_cvttps_epi32(fy), kz = _mm256_cvttps_epi32(fz);
      const __m256i in = _mm256_and_si256(_mm256_and_si256(_mm256_cmpeq_epi32(_mm256_min_epu32(kx, wm0), kx),
                                                           _mm256_cmpeq_epi32(_mm256_min_epu32(ky, wm1), ky)),
                                          _mm256_cmpeq_epi32(_mm256_min_epu32(kz, wm2), kz));
      if (_mm256_movemask_ps(_mm256_and_ps(safe, _mm256_castsi256_ps(in))) == 0xFF) {
        const __m256i key = _mm256_add_epi32(kx, _mm256_add_epi32(_mm256_mullo_epi32(ky, wsx), _mm256_mullo_epi32(kz, wsxy)));
        const __m256i last = _mm256_permutevar8x32_epi32(_mm256_castsi128_si256(prev), _mm256_set1_epi32(3));
        const __m256i before = _mm256_blend_epi32(_mm256_permutevar8x32_epi32(key, rot8), last, 0x01);
        __m256i same = _mm256_cmpeq_epi32(key, before);
        if (rk) {
          same = _mm256_or_si256(same, _mm256_cmpeq_epi32(key, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(rk + b))));
          _mm256_storeu_si256(reinterpret_cast<__m256i*>(rk + out.cols + b), key);
        }
        const unsigned att = static_cast<unsigned>(_mm256_movemask_ps(_mm256_castsi256_ps(same))) ^ 0xFFu;
        const __m256i perm = _mm256_load_si256(reinterpret_cast<const __m256i*>(kPackLanes8.p[att]));
        const __m256i pk = _mm256_permutevar8x32_epi32(key, perm);
        const __m256i pb = _mm256_permutevar8x32_epi32(_mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(b)), lanes8), perm);
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(keys + na), _mm256_cvtepi32_epi64(_mm256_castsi256_si128(pk)));
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(keys + na + 4), _mm256_cvtepi32_epi64(_mm256_extracti128_si256(pk, 1)));
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(idx + na), _mm256_cvtepu32_epi64(_mm256_castsi256_si128(pb)));
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(idx + na + 4), _mm256_cvtepu32_epi64(_mm256_extracti128_si256(pb, 1)));
        na += static_cast<std::size_t>(__builtin_popcount(att));
        prev = _mm256_extracti128_si256(key, 1);
        beam = _mm_add_epi32(beam, _mm_set1_epi32(8));
        b += 4;  // and 4 more by the loop
        continue;
      }
    }
    if (origins) _mm_prefetch(reinterpret_cast<const char*>(origins + 3 * b) + kGroupPrefetch, _MM_HINT_T0);
    __m128 r0 = _mm_loadu_ps(&pts[b].x), r1 = _mm_loadu_ps(&pts[b + 1].x);
    __m128 r2 = _mm_loadu_ps(&pts[b + 2].x), r3 = _mm_loadu_ps(&pts[b + 3].x);
    _MM_TRANSPOSE4_PS(r0, r1, r2, r3);  // r0: x of the 4 points, r1: y, r2: z
    const __m256d qx = _mm256_mul_pd(_mm256_sub_pd(_mm256_cvtps_pd(r0), o0), inv);
    const __m256d qy = _mm256_mul_pd(_mm256_sub_pd(_mm256_cvtps_pd(r1), o1), inv);
    const __m256d qz = _mm256_mul_pd(_mm256_sub_pd(_mm256_cvtps_pd(r2), o2), inv);
    const __m128i kx = _mm256_cvttpd_epi32(_mm256_round_pd(qx, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC));
    const __m128i ky = _mm256_cvttpd_epi32(_mm256_round_pd(qy, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC));
    const __m128i kz = _mm256_cvttpd_epi32(_mm256_round_pd(qz, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC));
    // 0 <= k <= n - 1 as unsigned: negative values (INT32_MIN included) are above n - 1
    const __m128i in = _mm_and_si128(_mm_and_si128(_mm_cmpeq_epi32(_mm_min_epu32(kx, m0), kx),
                                                   _mm_cmpeq_epi32(_mm_min_epu32(ky, m1), ky)),
                                     _mm_cmpeq_epi32(_mm_min_epu32(kz, m2), kz));
    const __m128i lin = _mm_add_epi32(kx, _mm_add_epi32(_mm_mullo_epi32(ky, sx), _mm_mullo_epi32(kz, sxy)));
    __m128i key = _mm_blendv_epi8(outside, lin, in);
    // A point inside the box is finite; the others need the finite test, and every beam the
    // origin's (|v| <= FLT_MAX fails for inf and NaN; v * 0 == 0 for the double origins).
    if (origins || _mm_movemask_ps(_mm_castsi128_ps(in)) != 0xF) {
      const __m128 fin = _mm_and_ps(_mm_and_ps(_mm_cmple_ps(_mm_and_ps(r0, abs_mask), flt_max),
                                               _mm_cmple_ps(_mm_and_ps(r1, abs_mask), flt_max)),
                                    _mm_cmple_ps(_mm_and_ps(r2, abs_mask), flt_max));  // false for NaN
      __m128i valid = _mm_castps_si128(fin);
      if (origins) {
        const double* o = origins + 3 * b;
        const unsigned f =
            static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(_mm256_mul_pd(_mm256_loadu_pd(o), zero), zero, _CMP_EQ_OQ))) |
            static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(_mm256_mul_pd(_mm256_loadu_pd(o + 4), zero), zero, _CMP_EQ_OQ))) << 4 |
            static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(_mm256_mul_pd(_mm256_loadu_pd(o + 8), zero), zero, _CMP_EQ_OQ))) << 8;
        const unsigned t = f & (f >> 1) & (f >> 2);  // bit 3l: all three coordinates of beam l
        const unsigned lanes = (t & 1u) | ((t >> 2) & 2u) | ((t >> 4) & 4u) | ((t >> 6) & 8u);
        const __m128i sel = _mm_and_si128(_mm_set1_epi32(static_cast<int>(lanes)), lane_bit);
        valid = _mm_and_si128(valid, _mm_cmpeq_epi32(sel, lane_bit));
      }
      key = _mm_blendv_epi8(no_point, key, valid);
    }
    const __m128i before = _mm_alignr_epi8(key, prev, 12);  // prev's last lane, k0, k1, k2
    prev = key;
    const __m128i is_no = _mm_cmpeq_epi32(key, no_point);
    __m128i same = _mm_or_si128(_mm_cmpeq_epi32(key, before), is_no);  // not listed, unless outside
    if (rk) {
      same = _mm_or_si128(same, _mm_cmpeq_epi32(key, _mm_loadu_si128(reinterpret_cast<const __m128i*>(rk + b))));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(rk + out.cols + b), key);
    }
    const unsigned att = static_cast<unsigned>(_mm_movemask_ps(
        _mm_castsi128_ps(_mm_or_si128(_mm_xor_si128(same, _mm_set1_epi32(-1)), _mm_cmpeq_epi32(key, outside)))));
    invalid += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(_mm_movemask_ps(_mm_castsi128_ps(is_no)))));
    // The listed lanes packed to the front and stored whole (no branch: about half of the steps
    // list a beam, at random); the next step overwrites the unlisted rest.
    const __m128i perm = _mm_load_si128(reinterpret_cast<const __m128i*>(kPackLanes.p[att]));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(keys + na), _mm256_cvtepi32_epi64(_mm_shuffle_epi8(key, perm)));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(idx + na), _mm256_cvtepu32_epi64(_mm_shuffle_epi8(beam, perm)));
    beam = _mm_add_epi32(beam, four);
    na += static_cast<std::size_t>(__builtin_popcount(att));
  }
  out.n = na;
  out.invalid = invalid;
  out.prev = _mm_extract_epi32(prev, 3);
  return n4;
}
#endif

/// Whether the grouping may use groupLanesAvx2: a lane kernel was chosen (the CPU has AVX2), and
/// keys and beam indices fit its int32 lanes.
inline bool groupInLanes(VoxelWalkKernel kernel, std::size_t voxels, std::size_t beams) {
#ifdef RANGENAV_VOXEL_AVX2
  constexpr std::size_t lim = static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()) - 2;
  return kernel != VoxelWalkKernel::Scalar && cpuHas(VoxelWalkKernel::Avx2) && voxels <= lim && beams <= lim;
#else
  (void)kernel, (void)voxels, (void)beams;
  return false;
#endif
}

/// Pass 3's update of one scan's marks: log-odds per OctoMap's rule.
struct UpdateRule {
  float hit, miss, lo, hi;  ///< [log-odds]
  std::uint32_t scan;       ///< stamp of this scan
};

#ifdef RANGENAV_VOXEL_AVX2
/// Pass 3 on a run of 8 voxels whose 8 marks (`word`, already read, not all 0) are at m: the
/// scalar update of every marked voxel (log-odds min(l + hit, hi) where the mark has bit 2, else
/// max(l + miss, lo); the scan stamp), the same float operations, without branches. `vox` points
/// to the 8 voxels as (float log-odds, uint32 stamp) pairs. Clears the marks and counts the hits
/// and misses.
__attribute__((target("avx2"))) inline void updateRun8Avx2(std::uint8_t* m, void* vox, std::uint64_t word,
                                                           const UpdateRule& u, std::size_t& n_hit,
                                                           std::size_t& n_miss) {
  constexpr std::uint64_t k01 = 0x0101010101010101ull, k7f = 0x7f7f7f7f7f7f7f7full, k80 = 0x8080808080808080ull;
  const std::size_t hits = static_cast<std::size_t>(__builtin_popcountll(word & (2 * k01)));
  const std::size_t marked = static_cast<std::size_t>(__builtin_popcountll((((word & k7f) + k7f) | word) & k80));
  n_hit += hits;
  n_miss += marked - hits;
  const __m256i zero = _mm256_setzero_si256(), two = _mm256_set1_epi64x(2);
  const __m256i log_lanes = _mm256_setr_epi32(-1, 0, -1, 0, -1, 0, -1, 0);  // the float of each pair
  const __m256i stamp = _mm256_set1_epi64x(static_cast<long long>(static_cast<std::uint64_t>(u.scan) << 32));
  const __m256 hit = _mm256_set1_ps(u.hit), miss = _mm256_set1_ps(u.miss), lo = _mm256_set1_ps(u.lo), hi = _mm256_set1_ps(u.hi);
  __m256i* const v = static_cast<__m256i*>(vox);
  for (int half = 0; half < 2; ++half) {
    const __m256i mk = _mm256_cvtepu8_epi64(_mm_cvtsi32_si128(static_cast<int>(word >> (32 * half))));
    const __m256i marked_v = _mm256_xor_si256(_mm256_cmpeq_epi64(mk, zero), _mm256_set1_epi64x(-1));
    const __m256i hit_v = _mm256_cmpeq_epi64(_mm256_and_si256(mk, two), two);
    const __m256i old = _mm256_loadu_si256(v + half);
    const __m256 l = _mm256_castsi256_ps(_mm256_and_si256(old, log_lanes));  // stamps zeroed: no float arithmetic on them
    // std::min(a, b) is a unless b < a: _mm256_min_ps(b, a) returns a unless b < a (no NaN here)
    const __m256 up = _mm256_min_ps(hi, _mm256_add_ps(l, hit));
    const __m256 down = _mm256_max_ps(lo, _mm256_add_ps(l, miss));
    const __m256i nl = _mm256_and_si256(_mm256_castps_si256(_mm256_blendv_ps(down, up, _mm256_castsi256_ps(hit_v))), log_lanes);
    const __m256i nv = _mm256_or_si256(nl, stamp);
    _mm256_storeu_si256(v + half, _mm256_blendv_epi8(old, nv, marked_v));
  }
  std::memset(m, 0, 8);
}
#endif

/// Walks the segments of a chunk with `kernel` (resolved, supported).
void walkChunk(Scratch& sc, const Eigen::Vector3i& dims, std::uint8_t* marks, VoxelWalkKernel kernel, ChunkStats& st) {
  const std::int64_t sentinel = static_cast<std::int64_t>(dims.x()) * dims.y() * dims.z();  // the spare mark
  switch (kernel) {
#ifdef RANGENAV_VOXEL_AVX512
    case VoxelWalkKernel::Avx512: walkChunkAvx512(sc, dims, marks, sentinel, st); return;
#endif
#ifdef RANGENAV_VOXEL_AVX2
    case VoxelWalkKernel::Avx2: walkChunkAvx2(sc, dims, marks, sentinel, st); return;
#endif
    default: walkChunkScalar(sc, dims, marks, st); return;
  }
}

/// Runs fn(c) for c in [0, chunks): on the calling thread for threads == 1, else with oneTBB in
/// `arena` (threads > 1) or in the caller's arena (threads == 0).
template <class Fn>
void forChunks(std::size_t chunks, std::size_t threads, tbb::task_arena* arena, Fn&& fn) {
  if (threads == 1 || chunks <= 1) {
    for (std::size_t c = 0; c < chunks; ++c) fn(c);
    return;
  }
  auto run = [&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks, 1), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t c = r.begin(); c != r.end(); ++c) fn(c);
    });
  };
  if (arena) arena->execute(run);
  else run();
}

// ---- Exact mode: coherent tiles of an organized scan ------------------------------------------
//
// The map of a scan depends only on the set of voxels its beams pass (the union), not on how
// many beams pass each voxel: at 10 cm a voxel of the benchmark's 640 x 480 scan is passed by
// some 360 beams. A beam whose every voxel is marked already changes nothing and need not be
// walked. The tile pass proves that for many neighbouring beams at once:
// - Seeds first: every 4th (8th, 16th) beam of every 4th (8th, 16th) row is walked, the
//   spacing chosen so that neighbouring seeds lie about a voxel apart at their points
//   (kSeedGap). The hits of each tile are marked as its beams are read.
// - A node is a square of beams of a 32 x 32 tile (sides 32, 16, 8, 4, 1). At the distance tau
//   [grid units] along each beam its beams lie within R_a(tau) = rho_a + tau * delta_a, per
//   axis, of the node's centre line oc + tau * a (rho: the spread of the starts about oc,
//   delta: of the unit directions about a; bounds built from the beams up, with slack for
//   rounding). Over a piece [tau0, tau1] they so lie in a capsule about that piece of the line.
// - A piece is covered when every voxel the capsule meets is marked (capsuleMarked: per row of
//   voxels only the reach of the capsule is read; the side behind the starts is exact on the
//   first piece). A node steps along its line in pieces of kTileStep while they are covered, as
//   far as its longest beam (beams that end before a piece do not matter to it); where a piece
//   is not covered, its children go on from there. A single beam's rest up to its point is
//   covered if the voxels of that segment are all marked; otherwise the beam is walked, whole,
//   with the same walk as always.
// - Beams that leave the box, or have no return, are walked (or skipped) as always.
// So every voxel is marked as by walking every beam, voxel for voxel: the tiles skip only beams
// whose voxels all carry a mark already, and marks only rise during a scan. The visit count of
// a skipped beam is 1 + the faces it crosses (ScanInsertResult::covered).

#ifdef RANGENAV_VOXEL_AVX2
constexpr bool kTilesBuilt = true;  ///< the tiles read and bound beams in AVX2 lanes only
#else
constexpr bool kTilesBuilt = false;
#endif
constexpr int kTile = 32;           ///< beams per tile side
constexpr double kSeedGap = 1.0;    ///< [voxels] the typical gap between neighbouring seeds at their points, at most
constexpr double kTileStep = 2.0;   ///< [voxels] a node's piece of its centre line
constexpr double kTileMaxR = 1.5;   ///< [voxels] a node whose beams spread wider hands over to its children
constexpr double kTileEps = 1e-6;   ///< [voxels] margin of the capsules against rounding
constexpr double kLeafTail = 6.0;   ///< [voxels] a single beam's rest longer than this is walked

/// Beams per side of the nodes of each level of a tile, from the tile down to single beams.
constexpr int kSide[] = {32, 16, 8, 4, 1};
constexpr int kLevels = sizeof(kSide) / sizeof(kSide[0]);
static_assert(kSide[0] == kTile && kSide[kLevels - 1] == 1, "a tile's levels run from the tile to single beams");

/// Four neighbouring beams of a row in grid units, one lane each.
struct TileBeam4 {
  double q0[3][4], q1[3][4], u[3][4];  ///< start, end, unit direction
  double len[4];                       ///< |q1 - q0|
  bool present[4];                     ///< a beam inside the box (else: no return, or walked as always)
  bool seed[4];                        ///< walked already as a seed beam
};

/// Where the tile pass reads beams in lanes: the points of a cloud, one origin or one per beam
/// (3 doubles each), and optionally T_world_sensor (R row-major, t) applied to both.
struct BeamSource {
  const CloudPoint* pts = nullptr;
  const double* origins = nullptr;  ///< null: `origin` for every beam
  double origin[3] = {0, 0, 0};
  bool transform = false;
  double R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, t[3] = {0, 0, 0};
};

/// The grid as the lane reader sees it.
struct BeamGrid {
  double org[3], inv, n[3];
  int m[3];
};

/// R p + t, each row as ((r0 x + r1 y) + r2 z) + t: insertScan with T_world_sensor and the lanes
/// of the tiles (rigidLanes) both compute it so, to the same doubles. (Eigen's `R * p + t`
/// associates its third row differently in an SSE2 build.)
__attribute__((always_inline)) inline void rigidPoint(const BeamSource& s, double x, double y, double z,
                                                      Eigen::Vector3d& out) {
  for (int i = 0; i < 3; ++i) out[i] = ((s.R[3 * i] * x + s.R[3 * i + 1] * y) + s.R[3 * i + 2] * z) + s.t[i];
}

#ifdef RANGENAV_VOXEL_AVX2
/// R p + t per lane, as rigidPoint computes it.
__attribute__((target("avx2"), always_inline)) inline void rigidLanes(const BeamSource& s, __m256d v[3]) {
  __m256d w[3];
  for (int i = 0; i < 3; ++i) {
    const __m256d a = _mm256_mul_pd(_mm256_set1_pd(s.R[3 * i]), v[0]);
    const __m256d b = _mm256_mul_pd(_mm256_set1_pd(s.R[3 * i + 1]), v[1]);
    const __m256d c = _mm256_mul_pd(_mm256_set1_pd(s.R[3 * i + 2]), v[2]);
    w[i] = _mm256_add_pd(_mm256_add_pd(_mm256_add_pd(a, b), c), _mm256_set1_pd(s.t[i]));
  }
  v[0] = w[0], v[1] = w[1], v[2] = w[2];
}

/// Beams b .. b+3 in AVX2 lanes, the same double operations as insertImpl's segment() without
/// max_range (and Eigen's norm): q0, q1, u and len into the lanes of out; per lane ok (point and origin
/// finite), in (both ends inside the box, len > 0) and the voxel of the point (hv, -1 outside).
__attribute__((target("avx2"), always_inline)) inline void readBeams4(const BeamSource& s, std::size_t b,
                                                                     const BeamGrid& g, TileBeam4& out, int ok[4],
                                                                     int in[4], int hv[4][3]) {
  __m128 r0 = _mm_loadu_ps(&s.pts[b].x), r1 = _mm_loadu_ps(&s.pts[b + 1].x), r2 = _mm_loadu_ps(&s.pts[b + 2].x),
         r3 = _mm_loadu_ps(&s.pts[b + 3].x);
  _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
  __m256d p[3] = {_mm256_cvtps_pd(r0), _mm256_cvtps_pd(r1), _mm256_cvtps_pd(r2)}, o[3];
  const __m256d zero = _mm256_setzero_pd();
  // finite: x - x == 0 fails for inf and NaN
  __m256d okm = _mm256_and_pd(_mm256_cmp_pd(_mm256_sub_pd(p[0], p[0]), zero, _CMP_EQ_OQ),
                              _mm256_and_pd(_mm256_cmp_pd(_mm256_sub_pd(p[1], p[1]), zero, _CMP_EQ_OQ),
                                            _mm256_cmp_pd(_mm256_sub_pd(p[2], p[2]), zero, _CMP_EQ_OQ)));
  if (s.origins) {
    const double* q = s.origins + 3 * b;
    for (int a = 0; a < 3; ++a) o[a] = _mm256_setr_pd(q[a], q[3 + a], q[6 + a], q[9 + a]);
  } else {
    for (int a = 0; a < 3; ++a) o[a] = _mm256_set1_pd(s.origin[a]);
  }
  for (int a = 0; a < 3; ++a) okm = _mm256_and_pd(okm, _mm256_cmp_pd(_mm256_sub_pd(o[a], o[a]), zero, _CMP_EQ_OQ));
  if (s.transform) {
    rigidLanes(s, p);
    rigidLanes(s, o);
  }
  const __m256d inv = _mm256_set1_pd(g.inv);
  __m256d q0[3], q1[3], d[3], hit = okm, inb = okm;
  __m128i v[3];
  for (int a = 0; a < 3; ++a) {
    const __m256d org = _mm256_set1_pd(g.org[a]), n = _mm256_set1_pd(g.n[a]);
    q0[a] = _mm256_mul_pd(_mm256_sub_pd(o[a], org), inv);
    q1[a] = _mm256_mul_pd(_mm256_sub_pd(p[a], org), inv);
    d[a] = _mm256_sub_pd(q1[a], q0[a]);
    const __m256d e_in = _mm256_and_pd(_mm256_cmp_pd(q1[a], zero, _CMP_GE_OQ), _mm256_cmp_pd(q1[a], n, _CMP_LT_OQ));
    const __m256d s_in = _mm256_and_pd(_mm256_cmp_pd(q0[a], zero, _CMP_GE_OQ), _mm256_cmp_pd(q0[a], n, _CMP_LT_OQ));
    hit = _mm256_and_pd(hit, e_in);
    inb = _mm256_and_pd(inb, _mm256_and_pd(e_in, s_in));
    // truncation = floor for q1 >= 0; lanes outside are not used
    v[a] = _mm_min_epi32(_mm256_cvttpd_epi32(_mm256_and_pd(q1[a], hit)), _mm_set1_epi32(g.m[a]));
  }
  const __m256d len2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(d[0], d[0]), _mm256_mul_pd(d[1], d[1])), _mm256_mul_pd(d[2], d[2]));
  const __m256d len = _mm256_sqrt_pd(len2);
  inb = _mm256_and_pd(inb, _mm256_cmp_pd(len, zero, _CMP_GT_OQ));
  const __m256d rlen = _mm256_div_pd(_mm256_set1_pd(1.0), len);  // u only bounds the tiles: one division
  for (int a = 0; a < 3; ++a) {
    _mm256_storeu_pd(out.q0[a], q0[a]);
    _mm256_storeu_pd(out.q1[a], q1[a]);
    _mm256_storeu_pd(out.u[a], _mm256_mul_pd(d[a], rlen));
  }
  _mm256_storeu_pd(out.len, len);
  alignas(16) int t_v[3][4];
  for (int a = 0; a < 3; ++a) _mm_store_si128(reinterpret_cast<__m128i*>(t_v[a]), v[a]);
  const int okb = _mm256_movemask_pd(okm), hitb = _mm256_movemask_pd(hit), inbb = _mm256_movemask_pd(inb);
  for (int k = 0; k < 4; ++k) {
    ok[k] = (okb >> k) & 1, in[k] = (inbb >> k) & 1;
    const bool h = (hitb >> k) & 1;
    for (int a = 0; a < 3; ++a) hv[k][a] = h ? t_v[a][k] : -1;
  }
}

/// readBeams4 for the groups [0, n) of a row from beam b on (4 beams each).
__attribute__((target("avx2"))) void readBeamGroups(const BeamSource& s, std::size_t b, std::size_t n, const BeamGrid& g,
                                                    TileBeam4* out, int (*ok)[4], int (*in)[4], int (*hv)[4][3]) {
  for (std::size_t q = 0; q < n; ++q) readBeams4(s, b + 4 * q, g, out[q], ok[q], in[q], hv[q]);
}
#endif

/// A square of beams of a tile and the bounds of its beams about its centre line.
struct TileNode {
  double oc[3], a[3];               ///< centre line oc + tau * a (a: the mean unit direction)
  double rho[3], delta[3];          ///< per axis: |q0 - oc| <= rho, |u - a| <= delta for every beam
  double len_max;                   ///< the longest beam
  double q0lo[3], q0hi[3];          ///< per axis the least and greatest start (exact)
  double ulo[3], uhi[3];            ///< per axis the least and greatest direction component
  int count;
};

/// A beam of a tile that is not covered: lane k of g.
struct TileWalk {
  const TileBeam4* g;
  int k;
};

/// The visits a walk of lane k of g counts, 1 + the faces it crosses (both ends inside the grid,
/// so >= 0), unless the beam crosses an edge or a corner exactly (see ScanInsertResult::covered).
inline std::int64_t coveredVisits(const TileBeam4& g, int k) {
  std::int64_t v = 1;
  for (int a = 0; a < 3; ++a) v += std::abs(static_cast<std::int64_t>(g.q1[a][k]) - static_cast<std::int64_t>(g.q0[a][k]));
  return v;
}

struct TileCtx {
  const TileBeam4* row = nullptr;  ///< beam (y, x) of the tile: lane x % 4 of row[y * stride + x / 4]
  std::size_t stride = 0;          ///< groups of 4 per row of the scan
  int w = 0, h = 0;                ///< beams of the tile per side (less at the scan's edges)
  std::vector<TileWalk> walks;     ///< the tile's beams to walk
  const TileBeam4& group(int y, int x) const { return row[static_cast<std::size_t>(y) * stride + static_cast<std::size_t>(x / 4)]; }
  static constexpr int kNodesPerSide = kTile / 4;  ///< at most, on the last level of nodes (4 x 4 beams)
  TileNode node[kLevels - 1][kNodesPerSide * kNodesPerSide];  ///< per level of nodes (kSide), node (y, x) at y * kNodesPerSide + x
  const std::uint8_t* marks;
  Eigen::Vector3i dims;
  std::size_t sx, sxy;
};

/// Whether the n bytes from row on are all nonzero; reads whole 8-byte words (the marks end in
/// 7 bytes of padding).
inline bool rowMarked(const std::uint8_t* row, int n) {
  constexpr std::uint64_t ones = 0x0101010101010101ull, highs = 0x8080808080808080ull;
  int x = 0;
  for (; x + 8 <= n; x += 8) {
    std::uint64_t w;
    std::memcpy(&w, row + x, 8);
    if ((w - ones) & ~w & highs) return false;  // a zero byte
  }
  if (x < n) {
    std::uint64_t w;
    std::memcpy(&w, row + x, 8);
    w |= (~std::uint64_t{0} << (8 * (n - x))) & ones;  // the bytes beyond the row count as marked
    if ((w - ones) & ~w & highs) return false;
  }
  return true;
}

/// Whether every voxel of the box [lo, hi] (grid units, clipped to the grid) is marked. marks
/// must be readable 7 bytes beyond the last voxel.
inline bool allMarked(const TileCtx& c, const double lo[3], const double hi[3]) {
  int l[3], h[3];
  for (int a = 0; a < 3; ++a) {
    l[a] = static_cast<int>(std::max(lo[a], 0.0));
    h[a] = static_cast<int>(std::min(hi[a], static_cast<double>(c.dims[a] - 1)));
    if (l[a] > h[a]) return true;  // nothing of the grid (eligible beams lie inside it)
  }
  const int nx = h[0] - l[0] + 1;
  for (int z = l[2]; z <= h[2]; ++z)
    for (int y = l[1]; y <= h[1]; ++y) {
      const std::uint8_t* row = c.marks + static_cast<std::size_t>(l[0]) + c.sx * static_cast<std::size_t>(y) +
                                c.sxy * static_cast<std::size_t>(z);
      if (!rowMarked(row, nx)) return false;
    }
  return true;
}

#ifdef RANGENAV_VOXEL_AVX2
/// The bounds of a node of 4 x 4 beams (rows [y0, y1) of the group g0 and those below it, lanes
/// [0, nk)) in AVX2 lanes: the sums, minima and maxima of q0 and u per axis, the longest beam.
__attribute__((target("avx2"))) inline int nodeSums4(const TileBeam4* g0, std::size_t stride, int rows, int nk,
                                                   double s0[3], double s1[3], double lo0[3], double hi0[3],
                                                   double lo1[3], double hi1[3], double& len_max) {
  const __m256d inf = _mm256_set1_pd(kInf), ninf = _mm256_set1_pd(-kInf), zero = _mm256_setzero_pd();
  const __m256i lane = _mm256_setr_epi64x(0, 1, 2, 3);
  const __m256d in_lanes = _mm256_castsi256_pd(_mm256_cmpgt_epi64(_mm256_set1_epi64x(nk), lane));
  __m256d vs0[3], vs1[3], vl0[3], vh0[3], vl1[3], vh1[3], vlen = zero, vcount = zero;
  for (int a = 0; a < 3; ++a) vs0[a] = vs1[a] = zero, vl0[a] = vl1[a] = inf, vh0[a] = vh1[a] = ninf;
  for (int y = 0; y < rows; ++y) {
    const TileBeam4& g = g0[static_cast<std::size_t>(y) * stride];
    int pw;
    std::memcpy(&pw, g.present, 4);
    const __m256i pres = _mm256_cvtepu8_epi64(_mm_cvtsi32_si128(pw));
    const __m256d m = _mm256_and_pd(in_lanes, _mm256_castsi256_pd(_mm256_cmpgt_epi64(pres, _mm256_setzero_si256())));
    vcount = _mm256_add_pd(vcount, _mm256_and_pd(m, _mm256_set1_pd(1.0)));
    for (int a = 0; a < 3; ++a) {
      const __m256d q = _mm256_loadu_pd(g.q0[a]), u = _mm256_loadu_pd(g.u[a]);
      vs0[a] = _mm256_add_pd(vs0[a], _mm256_and_pd(m, q));
      vs1[a] = _mm256_add_pd(vs1[a], _mm256_and_pd(m, u));
      vl0[a] = _mm256_min_pd(vl0[a], _mm256_blendv_pd(inf, q, m));
      vh0[a] = _mm256_max_pd(vh0[a], _mm256_blendv_pd(ninf, q, m));
      vl1[a] = _mm256_min_pd(vl1[a], _mm256_blendv_pd(inf, u, m));
      vh1[a] = _mm256_max_pd(vh1[a], _mm256_blendv_pd(ninf, u, m));
    }
    vlen = _mm256_max_pd(vlen, _mm256_and_pd(m, _mm256_loadu_pd(g.len)));
  }
  alignas(32) double t[4];
  const auto sum = [](const double* v) { return (v[0] + v[1]) + (v[2] + v[3]); };
  const auto mn = [](const double* v) { return std::min(std::min(v[0], v[1]), std::min(v[2], v[3])); };
  const auto mx = [](const double* v) { return std::max(std::max(v[0], v[1]), std::max(v[2], v[3])); };
  for (int a = 0; a < 3; ++a) {
    _mm256_store_pd(t, vs0[a]), s0[a] = sum(t);
    _mm256_store_pd(t, vs1[a]), s1[a] = sum(t);
    _mm256_store_pd(t, vl0[a]), lo0[a] = mn(t);
    _mm256_store_pd(t, vh0[a]), hi0[a] = mx(t);
    _mm256_store_pd(t, vl1[a]), lo1[a] = mn(t);
    _mm256_store_pd(t, vh1[a]), hi1[a] = mx(t);
  }
  _mm256_store_pd(t, vlen), len_max = mx(t);
  _mm256_store_pd(t, vcount);
  return static_cast<int>(sum(t));
}
#endif

/// Whether every voxel that the capsule {c(tau) + r : tau in [t0, t1], |r_a| <= R[a]} with the
/// centre line c(tau) = oc + tau * dir meets is marked; voxels outside the grid are ignored. Per
/// row of voxels (y, z) only the part of the row the capsule can reach is read: the centre
/// line's parameters that reach the row in y and z bound the x range.
inline bool capsuleMarked(const TileCtx& c, const double oc[3], const double dir[3], double t0, double t1,
                          const double R[3], const double lo_exact[3], const double hi_exact[3]) {
  int l[3], h[3];
  for (int a = 0; a < 3; ++a) {
    const double p0 = oc[a] + t0 * dir[a], p1 = oc[a] + t1 * dir[a];
    l[a] = static_cast<int>(std::max({std::min(p0, p1) - R[a], lo_exact[a], 0.0}));
    h[a] = static_cast<int>(std::min({std::max(p0, p1) + R[a], hi_exact[a], static_cast<double>(c.dims[a] - 1)}));
    if (l[a] > h[a]) return true;
  }
  // the parameters [lo, hi] within [t0, t1] at which c_a(tau) lies within [v - R, v + 1 + R],
  // widened by a slack for rounding; false: none
  const double inv1 = dir[1] != 0.0 ? 1.0 / dir[1] : 0.0, inv2 = dir[2] != 0.0 ? 1.0 / dir[2] : 0.0;
  auto range = [&](int a, double inv, int v, double& lo, double& hi) {
    lo = t0, hi = t1;
    const double x0 = v - R[a] - oc[a], x1 = v + 1.0 + R[a] - oc[a];
    if (dir[a] == 0.0) return x0 <= 0.0 && 0.0 <= x1;
    double ta = x0 * inv, tb = x1 * inv;
    if (ta > tb) std::swap(ta, tb);
    const double slack = 1e-9 * (1.0 + std::abs(ta) + std::abs(tb));
    lo = std::max(lo, ta - slack), hi = std::min(hi, tb + slack);
    return lo <= hi;
  };
  constexpr int kMaxRows = 64;
  if (h[1] - l[1] >= kMaxRows) {  // a box this tall: the whole box
    const double lo[3] = {double(l[0]), double(l[1]), double(l[2])}, hi[3] = {double(h[0]), double(h[1]), double(h[2])};
    return allMarked(c, lo, hi);
  }
  double ylo[kMaxRows], yhi[kMaxRows];
  bool yok[kMaxRows];
  for (int y = l[1]; y <= h[1]; ++y) yok[y - l[1]] = range(1, inv1, y, ylo[y - l[1]], yhi[y - l[1]]);
  for (int z = l[2]; z <= h[2]; ++z) {
    double zl, zh;
    if (!range(2, inv2, z, zl, zh)) continue;
    for (int y = l[1]; y <= h[1]; ++y) {
      const int iy = y - l[1];
      if (!yok[iy]) continue;
      const double yl = std::max(ylo[iy], zl), yh = std::min(yhi[iy], zh);
      if (yl > yh) continue;
      const double xa = oc[0] + yl * dir[0], xb = oc[0] + yh * dir[0];
      const int x0 = std::max(l[0], static_cast<int>(std::max(std::min(xa, xb) - R[0], 0.0)));
      const int x1 = std::min(h[0], static_cast<int>(std::min(std::max(xa, xb) + R[0], static_cast<double>(c.dims[0] - 1))));
      if (x0 > x1) continue;
      const std::uint8_t* row = c.marks + static_cast<std::size_t>(x0) + c.sx * static_cast<std::size_t>(y) +
                                c.sxy * static_cast<std::size_t>(z);
      if (!rowMarked(row, x1 - x0 + 1)) return false;
    }
  }
  return true;
}

/// The bounds of the beams of every node of a tile, from the beams (last level) up: per axis a
/// node's spread covers its children's, |q0 - oc| <= |oc_child - oc| + rho_child (and so for
/// delta), with a relative slack for the rounding of these sums.
inline void tileBounds(TileCtx& c) {
  // the last level of nodes (4 x 4 beams: 4 rows of one group), from the beams
  constexpr int lb = kLevels - 2;
  static_assert(kSide[lb] == 4, "the last level of nodes is 4 x 4 beams, one group of each of 4 rows");
  for (int ny = 0; ny < kTile / 4; ++ny)
    for (int nx = 0; nx < kTile / 4; ++nx) {
      TileNode& nd = c.node[lb][ny * TileCtx::kNodesPerSide + nx];
      double s0[3] = {0, 0, 0}, s1[3] = {0, 0, 0}, lo0[3], hi0[3], lo1[3], hi1[3];
      for (int a = 0; a < 3; ++a) lo0[a] = lo1[a] = kInf, hi0[a] = hi1[a] = -kInf;
      nd.count = 0;
      nd.len_max = 0.0;
      const int y1 = std::min(4 * ny + 4, c.h), x0 = 4 * nx, nk = std::min(4, c.w - x0);
#ifdef RANGENAV_VOXEL_AVX2  // the tiles run only with a lane kernel (kTilesBuilt)
      if (nk > 0 && y1 > 4 * ny)
        nd.count = nodeSums4(&c.group(4 * ny, x0), c.stride, y1 - 4 * ny, nk, s0, s1, lo0, hi0, lo1, hi1, nd.len_max);
#endif
      if (nd.count == 0) continue;
      const double inv = 1.0 / nd.count;
      for (int a = 0; a < 3; ++a) {
        nd.oc[a] = s0[a] * inv, nd.a[a] = s1[a] * inv;
        // the farthest beam from the mean is at the min or the max
        nd.rho[a] = std::max(hi0[a] - nd.oc[a], nd.oc[a] - lo0[a]) * (1.0 + 1e-12) + 1e-12;
        nd.delta[a] = std::max(hi1[a] - nd.a[a], nd.a[a] - lo1[a]) * (1.0 + 1e-12) + 1e-15;
        nd.q0lo[a] = lo0[a], nd.q0hi[a] = hi0[a], nd.ulo[a] = lo1[a], nd.uhi[a] = hi1[a];
      }
    }
  for (int lv = kLevels - 3; lv >= 0; --lv) {
    const int per = kTile / kSide[lv], k = kSide[lv] / kSide[lv + 1];  // nodes per side, children per side
    for (int ny = 0; ny < per; ++ny)
      for (int nx = 0; nx < per; ++nx) {
        TileNode& nd = c.node[lv][ny * TileCtx::kNodesPerSide + nx];
        double s0[3] = {0, 0, 0}, s1[3] = {0, 0, 0};
        nd.count = 0;
        nd.len_max = 0.0;
        for (int y = ny * k; y < (ny + 1) * k; ++y)
          for (int x = nx * k; x < (nx + 1) * k; ++x) {
            const TileNode& ch = c.node[lv + 1][y * TileCtx::kNodesPerSide + x];
            if (ch.count == 0) continue;
            nd.count += ch.count;
            for (int a = 0; a < 3; ++a) s0[a] += ch.oc[a] * ch.count, s1[a] += ch.a[a] * ch.count;
            nd.len_max = std::max(nd.len_max, ch.len_max);
          }
        if (nd.count == 0) continue;
        const double inv = 1.0 / nd.count;
        for (int a = 0; a < 3; ++a) {
          nd.oc[a] = s0[a] * inv, nd.a[a] = s1[a] * inv, nd.rho[a] = 0.0, nd.delta[a] = 0.0;
          nd.q0lo[a] = nd.ulo[a] = kInf, nd.q0hi[a] = nd.uhi[a] = -kInf;
        }
        for (int y = ny * k; y < (ny + 1) * k; ++y)
          for (int x = nx * k; x < (nx + 1) * k; ++x) {
            const TileNode& ch = c.node[lv + 1][y * TileCtx::kNodesPerSide + x];
            if (ch.count == 0) continue;
            for (int a = 0; a < 3; ++a) {
              nd.q0lo[a] = std::min(nd.q0lo[a], ch.q0lo[a]), nd.q0hi[a] = std::max(nd.q0hi[a], ch.q0hi[a]);
              nd.ulo[a] = std::min(nd.ulo[a], ch.ulo[a]), nd.uhi[a] = std::max(nd.uhi[a], ch.uhi[a]);
              nd.rho[a] = std::max(nd.rho[a], (std::abs(ch.oc[a] - nd.oc[a]) + ch.rho[a]) * (1.0 + 1e-12) + 1e-12);
              nd.delta[a] = std::max(nd.delta[a], (std::abs(ch.a[a] - nd.a[a]) + ch.delta[a]) * (1.0 + 1e-12) + 1e-15);
            }
          }
      }
  }
}

/// Covers the beams of node (lv, ny, nx) from tau on; the beams it cannot cover are listed in c.walks.
void tileCover(TileCtx& c, int lv, int ny, int nx, double tau) {
  if (lv == kLevels - 1) {  // one beam: its rest, from tau to its point, is covered as one box or walked
    if (ny >= c.h || nx >= c.w) return;
    const TileBeam4& g = c.group(ny, nx);
    const int k = nx % 4;
    if (!g.present[k] || g.seed[k] || !(tau < g.len[k])) return;
    if (g.len[k] - tau <= kLeafTail) {
      // from its start the walk stays within the voxels of its two ends, exactly
      const double eps = tau == 0.0 ? 0.0 : kTileEps;
      double lo[3], hi[3];
      for (int a = 0; a < 3; ++a) {
        const double p0 = tau == 0.0 ? g.q0[a][k] : g.q0[a][k] + tau * g.u[a][k], p1 = g.q1[a][k];
        lo[a] = std::min(p0, p1) - eps, hi[a] = std::max(p0, p1) + eps;
      }
      if (allMarked(c, lo, hi)) return;
    }
    c.walks.push_back({&g, k});
    return;
  }
  const TileNode& nd = c.node[lv][ny * TileCtx::kNodesPerSide + nx];
  if (nd.count == 0) return;
  while (true) {
    const double t1 = std::min(tau + kTileStep, nd.len_max);
    if (!(t1 > tau)) break;
    double R[3], rmax = 0.0;
    for (int a = 0; a < 3; ++a) {
      R[a] = nd.rho[a] + t1 * nd.delta[a] + kTileEps;
      rmax = std::max(rmax, R[a]);
    }
    if (rmax > kTileMaxR) break;
    // On the first piece the side behind the starts is exact: a walk never enters a voxel behind
    // its start on an axis it moves away from, so starts on a voxel face (an origin on a corner
    // of the grid) leave the voxels behind out.
    double lo_exact[3] = {-kInf, -kInf, -kInf}, hi_exact[3] = {kInf, kInf, kInf};
    if (tau == 0.0)
      for (int a = 0; a < 3; ++a) {
        if (nd.ulo[a] >= 0.0) lo_exact[a] = nd.q0lo[a];
        if (nd.uhi[a] <= 0.0) hi_exact[a] = nd.q0hi[a];
      }
    if (!capsuleMarked(c, nd.oc, nd.a, tau, t1, R, lo_exact, hi_exact)) break;
    tau = t1;
  }
  const int k = kSide[lv] / kSide[lv + 1];
  for (int y = ny * k; y < (ny + 1) * k; ++y)
    for (int x = nx * k; x < (nx + 1) * k; ++x) tileCover(c, lv + 1, y, x, tau);
}

}  // namespace

const char* toString(VoxelWalkKernel k) {
  switch (k) {
    case VoxelWalkKernel::Auto: return "auto";
    case VoxelWalkKernel::Scalar: return "scalar";
    case VoxelWalkKernel::Avx2: return "avx2";
    case VoxelWalkKernel::Avx512: return "avx512";
  }
  return "?";
}

bool voxelWalkKernelSupported(VoxelWalkKernel k) { return cpuHas(k); }

VoxelWalkKernel voxelWalkKernelAuto() {
  if (cpuHas(VoxelWalkKernel::Avx512)) return VoxelWalkKernel::Avx512;
  if (cpuHas(VoxelWalkKernel::Avx2)) return VoxelWalkKernel::Avx2;
  return VoxelWalkKernel::Scalar;
}

namespace {
/// The kernel an insertion into a grid of `dims` runs: the requested one (ConfigError if the CPU
/// lacks it), Auto resolved; the lane kernels need voxel indices that fit their integer
/// products (beyond that the scalar walk runs, same voxels).
VoxelWalkKernel resolveKernel(VoxelWalkKernel k, const Eigen::Vector3i& dims) {
  if (!cpuHas(k))
    throw ConfigError(std::string("ScanInsertOptions: voxel walk kernel '") + toString(k) +
                      "' is not supported on this CPU or build");
  if (k == VoxelWalkKernel::Auto) k = voxelWalkKernelAuto();
  const std::int64_t plane = static_cast<std::int64_t>(dims.x()) * dims.y();
  if (k == VoxelWalkKernel::Avx512 && plane > std::numeric_limits<std::int32_t>::max()) return VoxelWalkKernel::Scalar;
  return k;
}
}  // namespace

void validate(const VoxelGridConfig& c, const char* where) {
  if (!(c.resolution_m > 0.0) || !std::isfinite(c.resolution_m))
    throw ConfigError(key(where, "resolution_m") + " must be a finite value > 0 [m], got " +
                      std::to_string(c.resolution_m));
  if (!c.origin_m.allFinite()) throw ConfigError(key(where, "origin_m") + " must be finite [m]");
  for (int a = 0; a < 3; ++a)
    if (!(c.size_m[a] > 0.0) || !std::isfinite(c.size_m[a]))
      throw ConfigError(key(where, "size_m") + " must be finite and > 0 on every axis [m], got " +
                        std::to_string(c.size_m[a]) + " on axis " + std::to_string(a));
  if (!(c.hit_log_odds > 0.0f)) throw ConfigError(key(where, "hit_log_odds") + " must be > 0");
  if (!(c.miss_log_odds < 0.0f)) throw ConfigError(key(where, "miss_log_odds") + " must be < 0");
  if (!(c.clamp_min_log_odds < 0.0f)) throw ConfigError(key(where, "clamp_min_log_odds") + " must be < 0");
  if (!(c.clamp_max_log_odds > 0.0f)) throw ConfigError(key(where, "clamp_max_log_odds") + " must be > 0");
  if (!(c.occupied_threshold_log_odds >= c.clamp_min_log_odds && c.occupied_threshold_log_odds <= c.clamp_max_log_odds))
    throw ConfigError(key(where, "occupied_threshold_log_odds") + " must lie in [clamp_min_log_odds, clamp_max_log_odds]");
  double total = 1.0;
  for (int a = 0; a < 3; ++a) {
    const double n = std::ceil(c.size_m[a] / c.resolution_m - 1e-9);
    if (n > static_cast<double>(std::numeric_limits<int>::max() / 2))
      throw ConfigError(key(where, "size_m") + " / resolution_m gives too many voxels on axis " + std::to_string(a));
    total *= n;
  }
  if (total > static_cast<double>(c.max_voxels))
    throw ConfigError(key(where, "size_m") + " at this resolution_m needs " + std::to_string(total) +
                      " voxels, more than max_voxels = " + std::to_string(c.max_voxels));
}

VoxelGrid::VoxelGrid(const VoxelGridConfig& cfg) : cfg_(cfg) {
  validate(cfg_);
  for (int a = 0; a < 3; ++a)
    dims_[a] = std::max(1, static_cast<int>(std::ceil(cfg_.size_m[a] / cfg_.resolution_m - 1e-9)));
  inv_res_ = 1.0 / cfg_.resolution_m;
  voxels_.assign(static_cast<std::size_t>(dims_.x()) * dims_.y() * dims_.z(), Voxel{0.0f, 0});
  marks_.assign(voxels_.size() + 8, 0);  // the spare slot, and 7 bytes that 8-byte reads may touch
}

Eigen::Vector3i VoxelGrid::voxelOf(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d q = (p - cfg_.origin_m) * inv_res_;
  return Eigen::Vector3i(static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())),
                         static_cast<int>(std::floor(q.z())));
}

VoxelState VoxelGrid::stateAt(const Eigen::Vector3d& p) const {
  if (!p.allFinite()) return VoxelState::Unknown;
  const Eigen::Vector3d q = (p - cfg_.origin_m) * inv_res_;
  for (int a = 0; a < 3; ++a)
    if (!(q[a] >= 0.0 && q[a] < dims_[a])) return VoxelState::Unknown;
  const Eigen::Vector3i v = voxelOf(p);
  return inside(v) ? state(v) : VoxelState::Unknown;
}

void VoxelGrid::setState(const Eigen::Vector3i& v, VoxelState s) {
  Voxel& x = voxels_[index(v)];
  switch (s) {
    case VoxelState::Unknown: x = Voxel{0.0f, 0}; break;
    case VoxelState::Empty: x = Voxel{cfg_.clamp_min_log_odds, std::max<std::uint32_t>(scans_, 1)}; break;
    case VoxelState::Occupied: x = Voxel{cfg_.clamp_max_log_odds, std::max<std::uint32_t>(scans_, 1)}; break;
  }
}

void VoxelGrid::setLogOdds(const Eigen::Vector3i& v, float l) {
  voxels_[index(v)] =
      Voxel{std::clamp(l, cfg_.clamp_min_log_odds, cfg_.clamp_max_log_odds), std::max<std::uint32_t>(scans_, 1)};
}

void VoxelGrid::clear() {
  std::fill(voxels_.begin(), voxels_.end(), Voxel{0.0f, 0});
  scans_ = 0;
}

VoxelStateCounts VoxelGrid::countStates() const {
  VoxelStateCounts c;
  for (const Voxel& v : voxels_) {
    switch (stateOf(v)) {
      case VoxelState::Unknown: ++c.unknown; break;
      case VoxelState::Empty: ++c.empty; break;
      case VoxelState::Occupied: ++c.occupied; break;
    }
  }
  return c;
}

std::vector<Eigen::Vector3d> VoxelGrid::occupiedCentres() const {
  std::vector<Eigen::Vector3d> out;
  std::size_t idx = 0;
  for (int k = 0; k < dims_.z(); ++k)
    for (int j = 0; j < dims_.y(); ++j)
      for (int i = 0; i < dims_.x(); ++i, ++idx)
        if (stateOf(voxels_[idx]) == VoxelState::Occupied) out.push_back(voxelCentre(Eigen::Vector3i(i, j, k)));
  return out;
}

std::vector<Eigen::Vector3i> VoxelGrid::traverse(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  std::vector<Eigen::Vector3i> out;
  traverseGridSegment((a - cfg_.origin_m) * inv_res_, (b - cfg_.origin_m) * inv_res_, dims_,
                      [&](int i, int j, int k, std::size_t) { out.emplace_back(i, j, k); });
  return out;
}

std::uint32_t VoxelGrid::beginScan() {
  if (scans_ == std::numeric_limits<std::uint32_t>::max()) {
    // Stamps only need to tell "this scan" from "earlier": renumber all observed voxels to 1.
    for (Voxel& v : voxels_)
      if (v.last_scan != 0) v.last_scan = 1;
    scans_ = 1;
  }
  return ++scans_;
}

template <class PointAt, class OriginAt, class Group, class Source>
ScanInsertResult VoxelGrid::insertImpl(std::size_t n, int rows, int cols, PointAt&& point_at, OriginAt&& origin_at,
                                       Group&& group, const Source& source, const ScanInsertOptions& opts) {
  if (!(opts.max_range_m > 0.0))
    throw ConfigError("ScanInsertOptions: max_range_m must be > 0 [m] (infinity for no limit)");
  const VoxelWalkKernel kernel = resolveKernel(opts.kernel, dims_);
  ScanInsertResult r;
  r.beams = n;
  r.kernel = kernel;
  const std::uint32_t scan = beginScan();
  const double max_range = opts.max_range_m;
  const bool limited = std::isfinite(max_range);
  const std::size_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<ChunkStats> stats(chunks);
  std::uint8_t* const marks = marks_.data();
  std::optional<tbb::task_arena> arena;  // one for the three passes
  if (opts.threads > 1) arena.emplace(static_cast<int>(opts.threads));
  tbb::task_arena* const arena_ptr = arena ? &*arena : nullptr;
  // Marks must be all 0 between scans: an exception (allocation) part way leaves none behind.
  struct MarksGuard {
    std::vector<std::uint8_t>& marks;
    bool armed = true;
    ~MarksGuard() {
      if (armed) std::fill(marks.begin(), marks.end(), std::uint8_t{0});
    }
  } guard{marks_};

  const Eigen::Vector3d dims_d = dims_.cast<double>();
  // The segment of beam b in grid units (0: no return, 1: a beam, 2: a beam cut to max_range);
  // hv: the voxel holding its point inside the box, hv[0] = -1 for none (no hit).
  const int mx = dims_.x() - 1, my = dims_.y() - 1, mz = dims_.z() - 1;
  const std::size_t sx = static_cast<std::size_t>(dims_.x()), sxy = sx * static_cast<std::size_t>(dims_.y());
  auto voxelIndex = [&](const int* v) {
    return static_cast<std::size_t>(v[0]) + sx * static_cast<std::size_t>(v[1]) + sxy * static_cast<std::size_t>(v[2]);
  };
  auto segment = [&](std::size_t b, Eigen::Vector3d& q0, Eigen::Vector3d& q1, int* hv) -> int {
    Eigen::Vector3d p, o;
    if (!point_at(b, p) || !origin_at(b, o)) return 0;
    q0 = (o - cfg_.origin_m) * inv_res_;
    q1 = (p - cfg_.origin_m) * inv_res_;
    // One test decides both: a beam longer than max_range marks no hit and is cut to max_range.
    const double len2 = (p - o).squaredNorm();
    const bool too_long = limited && len2 > max_range * max_range;
    hv[0] = -1;
    if (!too_long && q1.x() >= 0.0 && q1.y() >= 0.0 && q1.z() >= 0.0 && q1.x() < dims_d.x() && q1.y() < dims_d.y() &&
        q1.z() < dims_d.z()) {
      hv[0] = std::min(static_cast<int>(q1.x()), mx), hv[1] = std::min(static_cast<int>(q1.y()), my),
      hv[2] = std::min(static_cast<int>(q1.z()), mz);
    }
    if (!too_long) return 1;
    p = o + (p - o) * (max_range / std::sqrt(len2));
    q1 = (p - cfg_.origin_m) * inv_res_;
    return 2;
  };
  // Exact mode on an organized scan, one thread: coherent tiles (tileCover) skip the beams whose
  // voxels are all marked already.
  std::size_t covered_beams = 0;  // tiles: beams not walked
  const bool tiled = kTilesBuilt && opts.mode == InsertMode::Exact && opts.threads == 1 &&
                     kernel != VoxelWalkKernel::Scalar && rows >= 4 && cols >= 4 &&
                     static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols) == n;

  // Pass 1: free space. Every walk raises the marks of the voxels it passes to 1; the voxels
  // holding the hits are listed per chunk.
  if (opts.mode == InsertMode::Discretized) {
    // One ray per distinct endpoint voxel: a serial pass groups the beams by the voxel their
    // point lies in (the first beam of a group, in index order, gives the ray's origin, so the
    // rays do not depend on the thread count); beams ending outside the box have no voxel here
    // and are walked each. Then the rays are walked in chunks as the beams are in Exact mode.
    std::vector<Eigen::Vector3d>& ray0 = ray_scratch_[0];
    std::vector<Eigen::Vector3d>& ray1 = ray_scratch_[1];
    std::vector<std::size_t>& ends = end_scratch_;
    ray0.clear(), ray1.clear(), ends.clear();
    const double res = cfg_.resolution_m;
    // The grouping pass lists the beams whose voxel differs from the previous beam's (most
    // consecutive beams of a scan end in the same voxel) with their voxel keys; the look-ups
    // then run on that list only, against the marks (a voxel's mark is raised when its ray is
    // made, and dropped again below). The full per-beam work runs only for the first beam of a
    // voxel and for beams ending outside the box.
    if (slow_scratch_.size() < n + 8) {  // the lane grouping stores 8 entries at a time
      slow_scratch_.resize(n + 8);
      key_scratch_.resize(n + 8);
    }
    GroupList list;
    list.idx = slow_scratch_.data();
    list.key = key_scratch_.data();
    GroupGrid gg;
    for (int a = 0; a < 3; ++a) {
      gg.org[a] = cfg_.origin_m[a];
      gg.n[a] = dims_d[a];
      gg.m[a] = dims_[a] - 1;
    }
    gg.inv = inv_res_;
    gg.sx = static_cast<std::int64_t>(sx), gg.sxy = static_cast<std::int64_t>(sxy);
    floatGroupBounds(gg);
    group(groupInLanes(kernel, voxels_.size(), n), gg, list);
    const std::size_t skipped = list.invalid;
    // The look-ups, without branches: the listed beams whose voxel has no ray yet (and those
    // ending outside) are kept, in order, in the front of the list.
    std::size_t fresh_n = 0;
    std::uint8_t no_voxel = 0;
    for (std::size_t a = 0; a < list.n; ++a) {
      const std::int64_t kj = list.key[a];
      const bool inside = kj != kOutside;
      std::uint8_t* const slot = inside ? marks + kj : &no_voxel;
      const bool fresh = !inside || *slot == 0;
      *slot = 4;
      list.idx[fresh_n] = list.idx[a];
      list.key[fresh_n] = kj;
      fresh_n += fresh ? 1 : 0;
    }
    for (std::size_t a = 0; a < fresh_n; ++a) {
      const std::int64_t kj = list.key[a];
      const bool inside = kj != kOutside;
      const std::size_t b = list.idx[a];
      Eigen::Vector3d p = Eigen::Vector3d::Zero(), o = Eigen::Vector3d::Zero();
      point_at(b, p);  // both valid: the beam has a key
      origin_at(b, o);
      ray0.push_back((o - cfg_.origin_m) * inv_res_);
      if (inside) {
        const std::size_t ku = static_cast<std::size_t>(kj);
        ends.push_back(ku);
        const std::size_t k = ku / sxy, rest = ku - k * sxy;
        ray1.emplace_back(static_cast<double>(rest % sx) + 0.5, static_cast<double>(rest / sx) + 0.5,
                          static_cast<double>(k) + 0.5);  // the voxel centre
      } else {
        ends.push_back(std::numeric_limits<std::size_t>::max());
        ray1.push_back((p - cfg_.origin_m) * inv_res_);
      }
    }
    for (std::size_t i : ends)
      if (i != std::numeric_limits<std::size_t>::max()) marks[i] = 0;  // back to "not passed"
    const std::size_t rays = ray0.size();
    r.rays = rays;
    const std::size_t ray_chunks = (rays + kChunk - 1) / kChunk;
    stats.assign(std::max<std::size_t>(ray_chunks, 1), ChunkStats{});
    stats[0].skipped_invalid = skipped;
    forChunks(ray_chunks, opts.threads, arena_ptr, [&](std::size_t c) {
      Scratch& sc = threadScratch();
      sc.segs.reset(kChunk);
      ChunkStats& st = stats[c];
      const std::size_t b0 = c * kChunk, b1 = std::min(rays, (c + 1) * kChunk);
      for (std::size_t b = b0; b < b1; ++b) {
        const Eigen::Vector3d& q0 = ray0[b];
        Eigen::Vector3d q1 = ray1[b];
        const double len2 = (q1 - q0).squaredNorm() * (res * res);
        if (limited && len2 > max_range * max_range) {
          q1 = q0 + (q1 - q0) * (max_range / std::sqrt(len2));
          ++st.truncated;
        } else if (ends[b] != std::numeric_limits<std::size_t>::max()) {
          st.hit_voxels.push_back(ends[b]);
          const int k = static_cast<int>(ends[b] / (static_cast<std::size_t>(dims_.x()) * dims_.y()));
          const std::size_t rest = ends[b] - static_cast<std::size_t>(k) * dims_.x() * dims_.y();
          st.grow(static_cast<int>(rest % dims_.x()), static_cast<int>(rest / dims_.x()), k);
        }
        sc.segs.push(q0, q1);
      }
      walkChunk(sc, dims_, marks, kernel, st);
    });
  } else if (tiled) {
    // a function of its own, so that the other paths of insertImpl keep their inlining
    [&]() __attribute__((noinline)) {
    // Exact mode on an organized scan (tileCover): the seed beams are walked, then tile by tile
    // the beams are read (hits marked, beams leaving the box walked), covered, and the beams not
    // covered walked, so that the next tile finds their marks.
    stats.assign(1, ChunkStats{});
    ChunkStats& st = stats[0];
    st.hit_voxels.reserve(n);
    Scratch& sc = threadScratch();
    sc.segs.reset(kChunk);
    auto flush = [&] {
      if (sc.segs.n == 0) return;
      walkChunk(sc, dims_, marks, kernel, st);
      sc.segs.reset(kChunk);
    };
    auto walk = [&](const Eigen::Vector3d& q0, const Eigen::Vector3d& q1) {
      sc.segs.push(q0, q1);
      if (sc.segs.n == kChunk) flush();
    };
    const std::size_t ucols = static_cast<std::size_t>(cols);
    // the beams in lanes where the source allows (no max_range: the scalar path cuts beams)
    [[maybe_unused]] const bool lane_read = source.pts != nullptr && !limited;
    BeamGrid beam_grid;
    for (int a = 0; a < 3; ++a) beam_grid.org[a] = cfg_.origin_m[a], beam_grid.n[a] = dims_d[a], beam_grid.m[a] = dims_[a] - 1;
    beam_grid.inv = inv_res_;
    static thread_local std::vector<TileBeam4> tile(kTile * kTile / 4);  // kTile rows of kTile / 4 groups
    int lx = std::numeric_limits<int>::max(), ly = lx, lz = lx, hx = -1, hy = -1, hz = -1;
    std::size_t skipped = 0, truncated = 0;
    std::int64_t covered_visits = 0;
    // The seed spacing: the largest of 16, 8, 4 beams at which neighbouring seeds lie at most
    // kSeedGap apart at their points, for the median of a sample of neighbouring beam pairs (the
    // gap is the angle between the two beams times the length). Only the speed depends on it.
    std::size_t seed_every = 4;
    {
      std::vector<double> gaps;
      Eigen::Vector3d a0, a1, b0, b1;
      int hv[3];
      for (std::size_t row = 0; row < static_cast<std::size_t>(rows); row += 16)
        for (std::size_t col = 0; col + 1 < ucols; col += 16) {
          const std::size_t b = row * ucols + col;
          if (!segment(b, a0, a1, hv) || !segment(b + 1, b0, b1, hv)) continue;
          const double la = (a1 - a0).norm(), lb = (b1 - b0).norm();
          if (!(la > 0.0) || !(lb > 0.0) || !std::isfinite(la + lb)) continue;
          gaps.push_back(((a1 - a0) / la - (b1 - b0) / lb).norm() * std::min(la, lb));
        }
      if (!gaps.empty()) {
        std::nth_element(gaps.begin(), gaps.begin() + static_cast<std::ptrdiff_t>(gaps.size() / 2), gaps.end());
        const double g = gaps[gaps.size() / 2];
        for (std::size_t e : {16, 8}) {
          if (e * g <= kSeedGap) {
            seed_every = e;
            break;
          }
        }
      }
    }
    // A beam read, with q0, q1, u and len in lane k of g: its hit, seed flag and visits; a beam
    // leaving the box is walked as always (seeds were walked already) and left out of the tiles.
    auto take = [&](TileBeam4& g, int k, std::size_t row, std::size_t col, bool in, const int* hv) {
      if (hv[0] >= 0) {
        const std::size_t i = voxelIndex(hv);
        st.hit_voxels.push_back(i);
        marks[i] = 2;  // the walks store 1 over some; pass 2 sets them back
        lx = std::min(lx, hv[0]), ly = std::min(ly, hv[1]), lz = std::min(lz, hv[2]);
        hx = std::max(hx, hv[0]), hy = std::max(hy, hv[1]), hz = std::max(hz, hv[2]);
      }
      const bool seed = ((row | col) & (seed_every - 1)) == 0;  // seed_every: a power of 2
      g.present[k] = in;
      g.seed[k] = seed;
      if (!in) {
        if (!seed)
          walk(Eigen::Vector3d(g.q0[0][k], g.q0[1][k], g.q0[2][k]), Eigen::Vector3d(g.q1[0][k], g.q1[1][k], g.q1[2][k]));
        return;
      }
      if (seed) return;
      ++covered_beams;  // until tileCover lists it to be walked
      covered_visits += coveredVisits(g, k);
    };
    // Reads the beams of the tile at row r0, column c0 into out (kTile rows of kTile / 4 groups).
    auto readTile = [&](int r0, int c0, TileBeam4* out) {
      Eigen::Vector3d q0, q1;
      int hv[3];
      const std::size_t c_begin = static_cast<std::size_t>(c0);
      const std::size_t c_end = std::min(ucols, c_begin + kTile);
      for (int y = 0; y < kTile; ++y) {
        const std::size_t row = static_cast<std::size_t>(r0 + y);
        TileBeam4* const line = out + static_cast<std::size_t>(y) * (kTile / 4);
        if (r0 + y >= rows) {
          for (int q = 0; q < kTile / 4; ++q) std::fill(std::begin(line[q].present), std::end(line[q].present), false);
          continue;
        }
        std::size_t col = c_begin;
#ifdef RANGENAV_VOXEL_AVX2
        if (lane_read) {
          const std::size_t n4 = (c_end - c_begin) / 4;
          int ok[kTile / 4][4], in[kTile / 4][4], hv4[kTile / 4][4][3];
          readBeamGroups(source, row * ucols + c_begin, n4, beam_grid, line, ok, in, hv4);
          for (std::size_t q = 0; q < n4; ++q)
            for (int k = 0; k < 4; ++k) {
              if (!ok[q][k]) {
                line[q].present[k] = false;
                ++skipped;
                continue;
              }
              take(line[q], k, row, c_begin + 4 * q + static_cast<std::size_t>(k), in[q][k] != 0, hv4[q][k]);
            }
          col = c_begin + 4 * n4;
        }
#endif
        for (; col < c_begin + kTile; ++col) {
          TileBeam4& g = line[(col - c_begin) / 4];
          const int k = static_cast<int>(col % 4);
          g.present[k] = false;
          if (col >= c_end) continue;
          const int sg = segment(row * ucols + col, q0, q1, hv);
          if (sg == 0) {
            ++skipped;
            continue;
          }
          truncated += sg == 2;
          const Eigen::Vector3d d = q1 - q0;
          const double len = d.norm();
          const bool in = len > 0.0 && std::isfinite(len) && (q0.array() >= 0.0).all() &&
                          (q0.array() < dims_d.array()).all() && (q1.array() >= 0.0).all() &&
                          (q1.array() < dims_d.array()).all();
          for (int a = 0; a < 3; ++a) g.q0[a][k] = q0[a], g.q1[a][k] = q1[a], g.u[a][k] = d[a] / len;
          g.len[k] = len;
          take(g, k, row, col, in, hv);
        }
      }
    };
    {  // the seed beams, walked first
      Eigen::Vector3d q0, q1;
      int hv[3];
      for (int row = 0; row < rows; row += static_cast<int>(seed_every))
        for (int col = 0; col < cols; col += static_cast<int>(seed_every))
          if (segment(static_cast<std::size_t>(row) * ucols + static_cast<std::size_t>(col), q0, q1, hv)) walk(q0, q1);
      flush();
    }
    static thread_local std::unique_ptr<TileCtx> tc_owner;  // 60 KB: on the heap, kept from scan to scan
    if (!tc_owner) tc_owner = std::make_unique<TileCtx>();
    TileCtx& tc = *tc_owner;
    tc.marks = marks;
    tc.dims = dims_;
    tc.sx = sx, tc.sxy = sxy;
    tc.stride = kTile / 4;
    for (int r0 = 0; r0 < rows; r0 += kTile) {
      tc.h = std::min(kTile, rows - r0);
      for (int c0 = 0; c0 < cols; c0 += kTile) {
        readTile(r0, c0, tile.data());
        flush();  // the beams leaving the box
        tc.row = tile.data();
        tc.w = std::min(kTile, cols - c0);
        tileBounds(tc);
        tc.walks.clear();
        tileCover(tc, 0, 0, 0, 0.0);
        for (const TileWalk& tw : tc.walks) {  // walked whole: the voxels and visits of the beam walk
          const TileBeam4& g = *tw.g;
          const int k = tw.k;
          covered_visits -= coveredVisits(g, k);
          --covered_beams;
          walk(Eigen::Vector3d(g.q0[0][k], g.q0[1][k], g.q0[2][k]), Eigen::Vector3d(g.q1[0][k], g.q1[1][k], g.q1[2][k]));
        }
        flush();  // the walks of this tile mark before the next tile asks
      }
    }
    st.skipped_invalid = skipped;
    st.truncated = truncated;
    st.visits += covered_visits;
    if (hx >= 0) {
      st.grow(lx, ly, lz);
      st.grow(hx, hy, hz);
    }
    }();
  } else forChunks(chunks, opts.threads, arena_ptr, [&](std::size_t c) {
    Scratch& sc = threadScratch();
    sc.segs.reset(kChunk);
    ChunkStats& st = stats[c];
    const std::size_t b0 = c * kChunk, b1 = std::min(n, (c + 1) * kChunk);
    st.hit_voxels.reserve(b1 - b0);
    // Counters and the hit box in plain locals, so that the loop keeps them in registers.
    std::size_t skipped = 0;
    int lx = std::numeric_limits<int>::max(), ly = lx, lz = lx, hx = -1, hy = -1, hz = -1;
    Eigen::Vector3d q0, q1;
    int hv[3];
    for (std::size_t b = b0; b < b1; ++b) {
      const int s = segment(b, q0, q1, hv);
      if (s == 0) {
        ++skipped;
        continue;
      }
      if (hv[0] >= 0) {
        lx = std::min(lx, hv[0]), ly = std::min(ly, hv[1]), lz = std::min(lz, hv[2]);
        hx = std::max(hx, hv[0]), hy = std::max(hy, hv[1]), hz = std::max(hz, hv[2]);
        st.hit_voxels.push_back(voxelIndex(hv));
      }
      if (s == 2) ++st.truncated;
      sc.segs.push(q0, q1);
    }
    st.skipped_invalid = skipped;
    if (!st.hit_voxels.empty()) {
      st.grow(lx, ly, lz);
      st.grow(hx, hy, hz);
    }
    walkChunk(sc, dims_, marks, kernel, st);
  });

  // Pass 2, after all walks: hits raise their voxel's mark to 2 (occupied wins within the scan).
  forChunks(stats.size(), opts.threads, arena_ptr, [&](std::size_t c) {
    for (std::size_t i : stats[c].hit_voxels) __atomic_store_n(marks + i, std::uint8_t{2}, __ATOMIC_RELAXED);
  });

  ChunkStats all;
  std::int64_t visits = 0;
  for (const ChunkStats& st : stats) {
    r.skipped_invalid += st.skipped_invalid;
    r.truncated += st.truncated;
    r.outside_box += st.outside_box;
    r.hits += st.hit_voxels.size();
    visits += st.visits;
    for (int a = 0; a < 3; ++a) {
      all.lo[a] = std::min(all.lo[a], st.lo[a]);
      all.hi[a] = std::max(all.hi[a], st.hi[a]);
    }
  }
  r.voxels_traversed = static_cast<std::size_t>(visits);
  r.covered = covered_beams;
  if (opts.mode == InsertMode::Exact) r.rays = n - r.skipped_invalid;

  // Pass 3: one update per marked voxel of the touched box, marks back to 0; slices of constant
  // k in parallel (they share no voxel).
  if (all.lo[0] <= all.hi[0]) {
    const float hit = cfg_.hit_log_odds, miss = cfg_.miss_log_odds;
    const float lo = cfg_.clamp_min_log_odds, hi = cfg_.clamp_max_log_odds;
    const std::size_t width = static_cast<std::size_t>(all.hi[0] - all.lo[0] + 1);
    const std::size_t slices = static_cast<std::size_t>(all.hi[2] - all.lo[2] + 1);
    std::vector<std::pair<std::size_t, std::size_t>> counts(slices);  // (hit, missed) per slice
    static_assert(sizeof(Voxel) == 8 && offsetof(Voxel, last_scan) == 4, "pass 3 lanes read voxels as (float, uint32)");
#ifdef RANGENAV_VOXEL_AVX2
    const UpdateRule rule{hit, miss, lo, hi, scan};
    const bool lanes = kernel != VoxelWalkKernel::Scalar && cpuHas(VoxelWalkKernel::Avx2);
#endif
    forChunks(slices, opts.threads, arena_ptr, [&](std::size_t z) {
      const int k = all.lo[2] + static_cast<int>(z);
      std::size_t n_hit = 0, n_miss = 0;
      for (int j = all.lo[1]; j <= all.hi[1]; ++j) {
        const std::size_t base = index(Eigen::Vector3i(all.lo[0], j, k));
        std::uint8_t* const m = marks + base;
        Voxel* const vx = voxels_.data() + base;
        std::size_t i = 0;
        while (i < width) {
          if (i + 8 <= width) {  // skip unmarked runs 8 voxels at a time
            std::uint64_t word;
            std::memcpy(&word, m + i, 8);
            if (word == 0) {
              i += 8;
              continue;
            }
#ifdef RANGENAV_VOXEL_AVX2
            if (lanes) {
              updateRun8Avx2(m + i, vx + i, word, rule, n_hit, n_miss);
              i += 8;
              continue;
            }
#endif
          }
          const std::uint8_t mk = m[i];
          if (mk != 0) {
            Voxel& x = vx[i];
            x.last_scan = scan;
            if (mk & 2) {
              x.log_odds = std::min(x.log_odds + hit, hi);
              ++n_hit;
            } else {
              x.log_odds = std::max(x.log_odds + miss, lo);
              ++n_miss;
            }
            m[i] = 0;
          }
          ++i;
        }
      }
      counts[z] = {n_hit, n_miss};
    });
    for (const auto& [h, m] : counts) {
      r.voxels_hit += h;
      r.voxels_missed += m;
    }
  }
  guard.armed = false;
  return r;
}

namespace {
/// Whether all three coordinates are finite (inlined: Eigen's allFinite is not always).
__attribute__((always_inline)) inline bool finite3(const double* v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

/// The point of beam b of a cloud in the world frame, as insertImpl reads it.
inline bool cloudPoint(const OrganizedCloud& cloud, std::size_t b, Eigen::Vector3d& p) {
  const CloudPoint& c = cloud.points[b];
  if (!isFinite(c)) return false;
  p = Eigen::Vector3d(c.x, c.y, c.z);
  return true;
}

/// The grouping of a cloud in the world frame (origins: 3 doubles per beam, or null for one
/// finite origin), in AVX2 lanes where allowed, the tail one by one.
void groupWorldCloud(const OrganizedCloud& cloud, const double* origins, bool lanes, const GroupGrid& g,
                     std::vector<std::int32_t>& row_keys, GroupList& out) {
  std::size_t from = 0;
#ifdef RANGENAV_VOXEL_AVX2
  if (lanes) {
    // rows of at least 8 beams: the beam one row up of every lane is then done before the step
    if (cloud.rows > 1 && cloud.cols >= 8 &&
        static_cast<std::size_t>(cloud.rows) * static_cast<std::size_t>(cloud.cols) == cloud.size()) {
      out.cols = static_cast<std::size_t>(cloud.cols);
      if (row_keys.size() < out.cols + cloud.size() + 8) row_keys.resize(out.cols + cloud.size() + 8);
      out.row_keys = row_keys.data();
    }
    from = groupLanesAvx2(cloud.points.data(), origins, cloud.size(), g, out);
  }
#else
  (void)row_keys;
  (void)lanes;
#endif
  groupScalar(
      from, cloud.size(), [&](std::size_t b, Eigen::Vector3d& p) { return cloudPoint(cloud, b, p); },
      [&](std::size_t b) {
        return !origins || finite3(origins + 3 * b);
      },
      g, out);
}
}  // namespace

ScanInsertResult VoxelGrid::insertScan(const OrganizedCloud& cloud, const Eigen::Vector3d& origin,
                                       const ScanInsertOptions& opts) {
  const bool origin_ok = origin.allFinite();
  BeamSource src;
  src.pts = cloud.points.data();
  for (int k = 0; k < 3; ++k) src.origin[k] = origin[k];
  return insertImpl(
      cloud.size(), cloud.rows, cloud.cols, [&](std::size_t b, Eigen::Vector3d& p) { return cloudPoint(cloud, b, p); },
      [&](std::size_t, Eigen::Vector3d& o) {
        o = origin;
        return origin_ok;
      },
      [&](bool lanes, const GroupGrid& g, GroupList& out) {
        if (!origin_ok) {  // every beam is skipped
          out.invalid = cloud.size();
          return;
        }
        groupWorldCloud(cloud, nullptr, lanes, g, row_scratch_, out);
      },
      src, opts);
}

ScanInsertResult VoxelGrid::insertScan(const OrganizedCloud& cloud, const std::vector<Eigen::Vector3d>& origins,
                                       const ScanInsertOptions& opts) {
  if (origins.size() != cloud.size())
    throw InputError("VoxelGrid::insertScan: " + std::to_string(origins.size()) + " beam origins for a cloud of " +
                     std::to_string(cloud.size()) + " points; expected one origin per point");
  static_assert(sizeof(Eigen::Vector3d) == 3 * sizeof(double), "origins are read as 3 doubles per beam");
  BeamSource src;
  src.pts = cloud.points.data();
  src.origins = origins.empty() ? nullptr : origins.front().data();
  if (!src.origins) src.pts = nullptr;  // an empty scan: nothing to read
  return insertImpl(
      cloud.size(), cloud.rows, cloud.cols, [&](std::size_t b, Eigen::Vector3d& p) { return cloudPoint(cloud, b, p); },
      [&](std::size_t b, Eigen::Vector3d& o) {
        o = origins[b];
        return finite3(o.data());
      },
      [&](bool lanes, const GroupGrid& g, GroupList& out) {
        groupWorldCloud(cloud, origins.empty() ? nullptr : origins.front().data(), lanes, g, row_scratch_, out);
      },
      src, opts);
}

ScanInsertResult VoxelGrid::insertScan(const OrganizedCloud& cloud, const std::vector<Eigen::Vector3d>& origins,
                                       const Eigen::Isometry3d& T_world_sensor, const ScanInsertOptions& opts) {
  if (origins.size() != cloud.size())
    throw InputError("VoxelGrid::insertScan: " + std::to_string(origins.size()) + " beam origins for a cloud of " +
                     std::to_string(cloud.size()) + " points; expected one origin per point");
  if (!T_world_sensor.matrix().allFinite())
    throw InputError("VoxelGrid::insertScan: T_world_sensor is not finite");
  const Eigen::Matrix3d R = T_world_sensor.linear();
  const Eigen::Vector3d t = T_world_sensor.translation();
  BeamSource src;
  src.pts = origins.empty() ? nullptr : cloud.points.data();
  src.origins = origins.empty() ? nullptr : origins.front().data();
  src.transform = true;
  for (int i = 0; i < 3; ++i) {
    src.t[i] = t[i];
    for (int j = 0; j < 3; ++j) src.R[3 * i + j] = R(i, j);
  }
  auto point_at = [&](std::size_t b, Eigen::Vector3d& p) {
    const CloudPoint& c = cloud.points[b];
    if (!isFinite(c)) return false;
    rigidPoint(src, c.x, c.y, c.z, p);
    return true;
  };
  return insertImpl(
      cloud.size(), cloud.rows, cloud.cols, point_at,
      [&](std::size_t b, Eigen::Vector3d& o) {
        if (!finite3(origins[b].data())) return false;
        rigidPoint(src, origins[b].x(), origins[b].y(), origins[b].z(), o);
        return true;
      },
      [&](bool, const GroupGrid& g, GroupList& out) {
        groupScalar(0, cloud.size(), point_at, [&](std::size_t b) { return finite3(origins[b].data()); }, g, out);
      },
      src, opts);
}

}  // namespace rangenav
