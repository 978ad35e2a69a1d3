#include "planning/Wavefront.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "core/Error.hpp"

namespace rangenav {

namespace {

constexpr std::int64_t kUnits = NavigationFunction::kUnitsPerCell;
constexpr std::int64_t kDiagUnits = 1414;  // round(1000 sqrt 2)

void checkCell(const CSpace& cs, Eigen::Vector2i c, const char* what) {
  if (!cs.inside(c.x(), c.y()))
    throw InputError(std::string("wavefront: ") + what + " cell (" + std::to_string(c.x()) + ", " + std::to_string(c.y()) +
                     ") is outside the " + std::to_string(cs.width) + " x " + std::to_string(cs.height) + " grid");
}

/// std::round (half away from zero) for 1 <= x < 2^53, inline: x - trunc(x) is exact there
/// (Sterbenz), so the comparison with 1/2 decides exactly as std::round does.
inline double roundAtLeastOne(double x) {
  const double t = static_cast<double>(static_cast<std::int64_t>(x));
  return x - t >= 0.5 ? t + 1.0 : t;
}

// Neighbour offsets (dx, dy); the first four are straight.
constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};

}  // namespace

double NavigationFunction::costToGoal_m(int col, int row) const {
  const NavigationFunction::Potential p = potentialAt(col, row);
  if (p == kUnreached) return std::numeric_limits<double>::infinity();
  return static_cast<double>(p) / kUnits * resolution_m;
}

namespace {

/// Padded neighbour offsets: straight (+x, -x, +y, -y), then diagonal with their two side cells.
struct Offsets {
  std::ptrdiff_t straight[4];
  std::ptrdiff_t diag[4];
  explicit Offsets(std::ptrdiff_t s)
      : straight{1, -1, s, -s}, diag{1 + s, 1 - s, -1 + s, -1 - s} {}
};

/// The allowed moves out of every padded cell as a byte: bit k (k < 4) the straight move
/// off.straight[k], bit 4 + k the diagonal move off.diag[k] with both side cells passable (no
/// corner cutting). Zero for impassable cells and the border. Moves are symmetric (a diagonal and
/// its reverse share the side cells), so the same mask serves the wavefront from the goal.
void buildMoveMasks(const NavigationFunction& nf, std::vector<std::uint8_t>& masks) {
  const std::size_t np = nf.passable.size();
  const std::ptrdiff_t s = nf.stride;
  masks.assign(np, 0);
  const std::uint8_t* p = nf.passable.data();
  std::uint8_t* m = masks.data();
  // Row 1 col 1 .. row height col width: every neighbour index (down to i - s - 1, up to
  // i + s + 1) is inside the padded array. The cells left out are border cells (mask 0).
  const std::size_t lo = static_cast<std::size_t>(s) + 1, hi = np - static_cast<std::size_t>(s) - 1;
  using U8 = std::uint8_t;
  for (std::size_t i = lo; i < hi; ++i) {  // uint8 throughout: vectorises
    const U8 e = p[i + 1], wv = p[i - 1], n = p[i + s], so = p[i - s];
    const U8 ne = static_cast<U8>(p[i + 1 + s] & e & n), se = static_cast<U8>(p[i + 1 - s] & e & so);
    const U8 nw = static_cast<U8>(p[i - 1 + s] & wv & n), sw = static_cast<U8>(p[i - 1 - s] & wv & so);
    const U8 bits = static_cast<U8>(e | wv << 1 | n << 2 | so << 3 | ne << 4 | se << 5 | nw << 6 | sw << 7);
    m[i] = static_cast<U8>(bits & static_cast<U8>(-p[i]));  // p is 0 or 1
  }
}

/// Moves worth relaxing out of a cell, by the move that set its final potential (index as in
/// buildMoveMasks: 0..3 straight +1, -1, +s, -s; 4..7 diagonal +1+s, +1-s, -1+s, -1-s; 8 = the
/// goal, reached by no move). A neighbour n of the cell c that is also a neighbour of c's parent
/// p, with the move p -> n allowed and w(p, n) <= w(p, c) + w(c, n), was offered
/// d(p) + w(p, n) <= d(c) + w(c, n) before c was popped (when p was, or, if p skipped it too,
/// earlier still by the same argument), so c -> n cannot lower it. Skipped: p itself and the two
/// cells beside p across the move, which p can always reach (a straight move into a passable
/// cell; for a diagonal arrival, no corner cutting made both side cells passable). Five of eight
/// moves remain.
constexpr std::uint8_t moveBit(int k) { return static_cast<std::uint8_t>(1u << k); }
constexpr std::uint8_t kKeepAfter[9] = {
    static_cast<std::uint8_t>(0xFF & ~(moveBit(1) | moveBit(6) | moveBit(7))),  // by +1: skip -1, -1+s, -1-s
    static_cast<std::uint8_t>(0xFF & ~(moveBit(0) | moveBit(4) | moveBit(5))),  // by -1: skip +1, +1+s, +1-s
    static_cast<std::uint8_t>(0xFF & ~(moveBit(3) | moveBit(5) | moveBit(7))),  // by +s: skip -s, +1-s, -1-s
    static_cast<std::uint8_t>(0xFF & ~(moveBit(2) | moveBit(4) | moveBit(6))),  // by -s: skip +s, +1+s, -1+s
    static_cast<std::uint8_t>(0xFF & ~(moveBit(7) | moveBit(1) | moveBit(3))),  // by +1+s: skip -1-s (p), -1, -s
    static_cast<std::uint8_t>(0xFF & ~(moveBit(6) | moveBit(1) | moveBit(2))),  // by +1-s: skip -1+s (p), -1, +s
    static_cast<std::uint8_t>(0xFF & ~(moveBit(5) | moveBit(0) | moveBit(3))),  // by -1+s: skip +1-s (p), +1, -s
    static_cast<std::uint8_t>(0xFF & ~(moveBit(4) | moveBit(0) | moveBit(2))),  // by -1-s: skip +1+s (p), +1, +s
    0xFF,                                                                       // the goal: every move
};

/// Plain NF1 with octile costs, exact: Dinitz's bucket queue with buckets one straight step
/// (1000 units) wide. Every step costs at least that much, so relaxing bucket k only feeds
/// buckets k + 1 (straight steps, and diagonal ones below the next boundary) and k + 2, and
/// every entry of bucket k is final or stale when the bucket is reached: the order inside a
/// bucket does not matter. Each bucket is kept as nine lists, one per move that pushed the entry,
/// processed list by list: entries of one list continue the same way, which keeps the "is this
/// neighbour improved" branches predictable (about 20 % faster than two FIFO queues merged by
/// key, which visit the wave ring in a scattered order), and lets kKeepAfter skip three of the
/// eight relaxations. Only allowed moves (the masks) are relaxed, so impassable cells keep
/// kUnreached. Entries are key << 32 | node.
void wavefrontUniform(NavigationFunction& nf, const std::uint8_t* masks, std::size_t goal) {
  using P = NavigationFunction::Potential;
  constexpr int kRing = 3, kLists = 9;
  const Offsets off(nf.stride);
  const std::ptrdiff_t move[8] = {off.straight[0], off.straight[1], off.straight[2], off.straight[3],
                                  off.diag[0],     off.diag[1],     off.diag[2],     off.diag[3]};
  P* pot = nf.potential.data();
  // Kept between calls: repeated planning reuses the pages.
  thread_local std::vector<std::uint64_t> lists[kRing][kLists];
  std::size_t len[kRing][kLists] = {};
  auto reserve = [&](int r, int l, std::size_t extra) {
    if (lists[r][l].size() < len[r][l] + extra) lists[r][l].resize(2 * (len[r][l] + extra) + 1024);
  };
  pot[goal] = 0;
  reserve(0, 8, 1);
  lists[0][8][len[0][8]++] = goal;  // key 0
  std::size_t pending = 1;
  for (std::uint64_t k = 0; pending > 0; ++k) {
    const int cur = static_cast<int>(k % kRing), next = static_cast<int>((k + 1) % kRing),
              after = static_cast<int>((k + 2) % kRing);
    const std::uint64_t after_from = (k + 2) * static_cast<std::uint64_t>(kUnits);  // first key of bucket k + 2
    for (int l = 0; l < kLists; ++l) {
      const std::size_t n = len[cur][l];
      if (n == 0) continue;
      pending -= n;
      // Each entry pushes at most one entry into each list: make room for n in every target.
      for (int j = 0; j < 8; ++j) reserve(next, j, n);
      for (int j = 4; j < 8; ++j) reserve(after, j, n);
      std::uint64_t* to_next[8];
      std::uint64_t* to_after[8] = {};
      std::size_t tn[8], ta[8] = {};
      for (int j = 0; j < 8; ++j) {
        to_next[j] = lists[next][j].data();
        tn[j] = len[next][j];
      }
      for (int j = 4; j < 8; ++j) {
        to_after[j] = lists[after][j].data();
        ta[j] = len[after][j];
      }
      const std::uint64_t* in = lists[cur][l].data();
      const unsigned keep = kKeepAfter[l];
      for (std::size_t i = 0; i < n; ++i) {
        const std::uint64_t e = in[i];
        const P key = static_cast<P>(e >> 32);
        const std::size_t b = static_cast<std::uint32_t>(e);
        if (key != pot[b]) continue;  // stale
        const unsigned mk = masks[b] & keep;
        const P ns = key + static_cast<P>(kUnits), nd = key + static_cast<P>(kDiagUnits);
        for (int j = 0; j < 4; ++j) {
          const std::size_t a = b + move[j];
          if (((mk >> j) & 1u) && ns < pot[a]) {
            pot[a] = ns;
            to_next[j][tn[j]++] = (static_cast<std::uint64_t>(ns) << 32) | a;
          }
        }
        const bool far = nd >= after_from;
        for (int j = 4; j < 8; ++j) {
          const std::size_t a = b + move[j];
          if (((mk >> j) & 1u) && nd < pot[a]) {
            pot[a] = nd;
            const std::uint64_t w = (static_cast<std::uint64_t>(nd) << 32) | a;
            if (far)
              to_after[j][ta[j]++] = w;
            else
              to_next[j][tn[j]++] = w;
          }
        }
      }
      for (int j = 0; j < 8; ++j) {
        pending += tn[j] - len[next][j];
        len[next][j] = tn[j];
      }
      for (int j = 4; j < 8; ++j) {
        pending += ta[j] - len[after][j];
        len[after][j] = ta[j];
      }
      len[cur][l] = 0;
    }
  }
}

/// Weighted wavefront: a bucket queue with buckets as wide as the cheapest step (1000 units,
/// every factor is >= 1; Dinitz's rule). Relaxing a node of bucket k gives keys in bucket k + 1
/// or later, so every node of bucket k is final when the bucket is reached and the order inside
/// a bucket does not matter: exact, and one ring slot per 1000 units instead of per unit.
/// Keys are compared in 64 bits, so a key that does not fit 32 bits (>= kUnreached) never
/// improves a potential. If that happened, a plannable cell next to a reached one is left
/// unreached: checked at the end, and an Error then, rather than a function that lies.
void wavefrontWeighted(NavigationFunction& nf, const std::uint8_t* masks, std::size_t goal, std::uint32_t max_cost) {
  using P = NavigationFunction::Potential;
  constexpr std::uint64_t kWidth = static_cast<std::uint64_t>(kUnits);
  const Offsets off(nf.stride);
  P* pot = nf.potential.data();
  const std::uint32_t* step_cost = nf.step_cost.data();
  const std::uint32_t* diag_cost = nf.diag_cost.data();
  std::size_t nb = 2;
  while (nb < max_cost / kWidth + 2) nb <<= 1;
  const std::uint64_t mask = nb - 1;
  thread_local std::vector<std::vector<std::uint64_t>> buckets;  // key << 32 | node
  if (buckets.size() < nb) buckets.resize(nb);
  for (auto& b : buckets) b.clear();
  pot[goal] = 0;
  buckets[0].push_back(goal);
  std::size_t pending = 1;
  bool near_limit = false;  // some candidate key did not fit 32 bits
  for (std::uint64_t k = 0; pending > 0; ++k) {
    auto& bucket = buckets[static_cast<std::size_t>(k & mask)];
    // Every entry of this bucket is final or stale; entries pushed meanwhile go to later buckets.
    pending -= bucket.size();
    for (const std::uint64_t e : bucket) {
      const std::uint64_t key = e >> 32;
      const std::size_t b = static_cast<std::uint32_t>(e);
      if (pot[b] != key) continue;  // stale
      const unsigned mk = masks[b];
      const std::uint64_t ns = key + step_cost[b], nd = key + diag_cost[b];
      const std::uint64_t ks = (ns / kWidth) & mask, kd = (nd / kWidth) & mask;
      near_limit |= nd >= NavigationFunction::kUnreached;
      for (int j = 0; j < 4; ++j) {
        const std::size_t a = b + off.straight[j];
        if (((mk >> j) & 1u) && ns < pot[a]) {
          pot[a] = static_cast<P>(ns);
          buckets[static_cast<std::size_t>(ks)].push_back((ns << 32) | a);
          ++pending;
        }
      }
      for (int j = 0; j < 4; ++j) {
        const std::size_t a = b + off.diag[j];
        if (((mk >> (4 + j)) & 1u) && nd < pot[a]) {
          pot[a] = static_cast<P>(nd);
          buckets[static_cast<std::size_t>(kd)].push_back((nd << 32) | a);
          ++pending;
        }
      }
    }
    bucket.clear();
  }
  if (!near_limit) return;
  const std::size_t np = nf.potential.size();
  for (std::size_t b = 0; b < np; ++b) {
    if (pot[b] == NavigationFunction::kUnreached) continue;
    for (int j = 0; j < 4; ++j)
      if ((((masks[b] >> j) & 1u) && pot[b + off.straight[j]] == NavigationFunction::kUnreached) ||
          (((masks[b] >> (4 + j)) & 1u) && pot[b + off.diag[j]] == NavigationFunction::kUnreached))
        throw Error("wavefront: a weighted potential exceeds 32 bits (about " +
                    std::to_string(NavigationFunction::kUnreached / kUnits) +
                    " straight steps of cost 1): lower clearance_weight or vision_weight, or use coarser cells");
  }
}

}  // namespace

NavigationFunction computeNavigationFunction(const CSpace& cs, Eigen::Vector2i goal, const WavefrontConfig& cfg) {
  NavigationFunction nf;
  computeNavigationFunction(cs, goal, cfg, nf);
  return nf;
}

void computeNavigationFunction(const CSpace& cs, Eigen::Vector2i goal, const WavefrontConfig& cfg, NavigationFunction& nf) {
  checkCell(cs, goal, "goal");
  if (!(cfg.clearance_weight >= 0.0) || !(cfg.vision_weight >= 0.0) || !std::isfinite(cfg.clearance_weight) ||
      !std::isfinite(cfg.vision_weight))
    throw ConfigError("wavefront: clearance_weight and vision_weight must be finite and >= 0");
  if (cfg.clearance_weight > 0.0 &&
      !(cfg.preferred_clearance_m > 0.0 && cfg.preferred_clearance_m <= cs.config.clearance_cap_m + 1e-12))
    throw ConfigError("wavefront: preferred_clearance_m must be in (0, clearance_cap_m = " +
                      std::to_string(cs.config.clearance_cap_m) + "] when clearance_weight > 0");
  if (static_cast<std::size_t>(cs.width + 2) * static_cast<std::size_t>(cs.height + 2) > 0xFFFFFFFFull)
    throw ConfigError("wavefront: grid too large");
  nf.width = cs.width;
  nf.height = cs.height;
  nf.stride = cs.width + 2;
  nf.resolution_m = cs.resolution_m;
  nf.goal = goal;
  nf.config = cfg;
  const int w = cs.width, h = cs.height;
  const std::size_t np = static_cast<std::size_t>(w + 2) * static_cast<std::size_t>(h + 2);
  nf.potential.resize(np);
  nf.passable.assign(np, 0);
  for (int row = 0; row < h; ++row) {
    const std::size_t o = cs.index(0, row), po = nf.paddedIndex(0, row);
    for (int c = 0; c < w; ++c)
      nf.passable[po + c] = cs.plannable[o + c] && (cfg.allow_unknown || !cs.overlaps_unknown[o + c]);
  }
  const bool uniform = cfg.clearance_weight == 0.0 && cfg.vision_weight == 0.0;
  std::uint32_t max_cost = static_cast<std::uint32_t>(kDiagUnits);
  nf.step_cost.clear();
  nf.diag_cost.clear();
  if (!uniform) {
    nf.step_cost.assign(np, static_cast<std::uint32_t>(kUnits));
    nf.diag_cost.assign(np, static_cast<std::uint32_t>(kDiagUnits));
    // Neighbouring cells often share clearance and class (open space at the cap): reuse the last
    // costs then. Same arithmetic as before, so the same integers.
    float last_clearance = -1.0f;
    bool last_vs = false;
    std::uint32_t last_sc = 0, last_dc = 0;
    for (int row = 0; row < h; ++row)
      for (int c = 0; c < w; ++c) {
        const std::size_t i = cs.index(c, row), pi = nf.paddedIndex(c, row);
        const float clr = cs.clearance_m[i];
        const bool vs = cs.classes[i] == ConfigClass::VisionSafe;
        if (clr != last_clearance || vs != last_vs) {
          double factor = 1.0;
          if (cfg.clearance_weight > 0.0)
            factor += cfg.clearance_weight * std::max(0.0, 1.0 - clr / cfg.preferred_clearance_m);
          if (!vs) factor += cfg.vision_weight;
          if (factor > 100.0) throw ConfigError("wavefront: 1 + clearance_weight + vision_weight must be <= 100");
          last_sc = static_cast<std::uint32_t>(roundAtLeastOne(kUnits * factor));
          last_dc = static_cast<std::uint32_t>(roundAtLeastOne(kUnits * std::sqrt(2.0) * factor));
          last_clearance = clr;
          last_vs = vs;
        }
        nf.step_cost[pi] = last_sc;
        nf.diag_cost[pi] = last_dc;
        max_cost = std::max(max_cost, last_dc);
      }
  }
  const std::size_t gi = nf.paddedIndex(goal.x(), goal.y());
  const bool keys_fit = static_cast<double>(np) * kDiagUnits < 4.0e9;
  std::fill(nf.potential.begin(), nf.potential.end(), NavigationFunction::kUnreached);
  if (!nf.passable[gi]) return;
  // The bucket entries hold 32-bit keys: a potential is at most (cells - 1) diagonal steps (keys_fit).
  thread_local std::vector<std::uint8_t> masks;
  buildMoveMasks(nf, masks);
  if (uniform && keys_fit) {
    wavefrontUniform(nf, masks.data(), gi);
  } else {
    if (uniform) {  // a huge grid: the bucket queue with the uniform costs
      nf.step_cost.assign(np, static_cast<std::uint32_t>(kUnits));
      nf.diag_cost.assign(np, static_cast<std::uint32_t>(kDiagUnits));
    }
    wavefrontWeighted(nf, masks.data(), gi, max_cost);
  }
}

PlanResult descend(const NavigationFunction& nf, Eigen::Vector2i start) {
  if (start.x() < 0 || start.y() < 0 || start.x() >= nf.width || start.y() >= nf.height)
    throw InputError("wavefront: start cell (" + std::to_string(start.x()) + ", " + std::to_string(start.y()) +
                     ") is outside the grid");
  PlanResult res;
  if (!nf.reached(start.x(), start.y())) return res;
  res.reachable = true;
  Eigen::Vector2i cur = start;
  res.path.push_back(cur);
  double len_cells = 0.0;
  while (cur != nf.goal) {
    const std::size_t b = nf.paddedIndex(cur.x(), cur.y());
    std::uint64_t best = UINT64_MAX;
    int best_k = -1;
    for (int k = 0; k < 8; ++k) {
      const std::size_t a = nf.paddedIndex(cur.x() + kDx[k], cur.y() + kDy[k]);  // the border is never passable
      if (!nf.passable[a] || nf.potential[a] == NavigationFunction::kUnreached) continue;
      if (k >= 4 && (!nf.passable[nf.paddedIndex(cur.x() + kDx[k], cur.y())] || !nf.passable[nf.paddedIndex(cur.x(), cur.y() + kDy[k])]))
        continue;
      const std::uint64_t v = static_cast<std::uint64_t>(nf.potential[a]) + (k < 4 ? nf.straightCostInto(a) : nf.diagonalCostInto(a));
      if (v < best) {
        best = v;
        best_k = k;
      }
    }
    if (best_k < 0 || best != nf.potential[b])
      throw Error("wavefront: inconsistent navigation function at cell (" + std::to_string(cur.x()) + ", " +
                  std::to_string(cur.y()) + ")");
    cur += Eigen::Vector2i(kDx[best_k], kDy[best_k]);
    len_cells += best_k < 4 ? 1.0 : std::sqrt(2.0);
    res.path.push_back(cur);
  }
  res.length_m = len_cells * nf.resolution_m;
  res.cost = nf.costToGoal_m(start.x(), start.y());
  return res;
}

PlanResult planWavefront(const CSpace& cspace, Eigen::Vector2i start, Eigen::Vector2i goal, const WavefrontConfig& config) {
  checkCell(cspace, start, "start");
  return descend(computeNavigationFunction(cspace, goal, config), start);
}

PlanResult shortestPathOctile(const std::vector<std::uint8_t>& passable, int w, int h, double resolution_m,
                              Eigen::Vector2i start, Eigen::Vector2i goal) {
  if (w <= 0 || h <= 0 || passable.size() != static_cast<std::size_t>(w) * h)
    throw InputError("shortestPathOctile: passable mask size disagrees with width x height");
  auto inside = [&](Eigen::Vector2i c) { return c.x() >= 0 && c.y() >= 0 && c.x() < w && c.y() < h; };
  if (!inside(start) || !inside(goal)) throw InputError("shortestPathOctile: start or goal outside the grid");
  auto idx = [w](int x, int y) { return static_cast<std::size_t>(y) * w + x; };
  PlanResult res;
  const std::size_t si = idx(start.x(), start.y()), gi = idx(goal.x(), goal.y());
  if (!passable[si] || !passable[gi]) return res;
  const double r2 = std::sqrt(2.0);
  auto heuristic = [&](int x, int y) {
    const int dx = std::abs(x - goal.x()), dy = std::abs(y - goal.y());
    return std::max(dx, dy) + (r2 - 1.0) * std::min(dx, dy);
  };
  const std::size_t n = passable.size();
  std::vector<double> g(n, std::numeric_limits<double>::infinity());
  std::vector<std::int64_t> parent(n, -1);
  std::vector<std::uint8_t> closed(n, 0);
  using Item = std::pair<double, std::size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  g[si] = 0.0;
  open.push({heuristic(start.x(), start.y()), si});
  while (!open.empty()) {
    const std::size_t a = open.top().second;
    open.pop();
    if (closed[a]) continue;
    closed[a] = 1;
    if (a == gi) break;
    const int ax = static_cast<int>(a % w), ay = static_cast<int>(a / w);
    for (int k = 0; k < 8; ++k) {
      const int x = ax + kDx[k], y = ay + kDy[k];
      if (x < 0 || y < 0 || x >= w || y >= h) continue;
      const std::size_t b = idx(x, y);
      if (!passable[b] || closed[b]) continue;
      if (k >= 4 && (!passable[idx(x, ay)] || !passable[idx(ax, y)])) continue;
      const double nd = g[a] + (k < 4 ? 1.0 : r2);
      if (nd < g[b]) {
        g[b] = nd;
        parent[b] = static_cast<std::int64_t>(a);
        open.push({nd + heuristic(x, y), b});
      }
    }
  }
  if (!closed[gi]) return res;
  res.reachable = true;
  for (std::int64_t c = static_cast<std::int64_t>(gi); c >= 0; c = parent[static_cast<std::size_t>(c)])
    res.path.push_back(Eigen::Vector2i(static_cast<int>(c % w), static_cast<int>(c / w)));
  std::reverse(res.path.begin(), res.path.end());
  res.length_m = g[gi] * resolution_m;
  res.cost = res.length_m;
  return res;
}

PlanResult shortestPathOctile(const CSpace& cs, Eigen::Vector2i start, Eigen::Vector2i goal, bool allow_unknown) {
  std::vector<std::uint8_t> pass(cs.plannable.size());
  for (std::size_t i = 0; i < pass.size(); ++i) pass[i] = cs.plannable[i] && (allow_unknown || !cs.overlaps_unknown[i]);
  return shortestPathOctile(pass, cs.width, cs.height, cs.resolution_m, start, goal);
}

}  // namespace rangenav
