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

// Neighbour offsets (dx, dy); the first four are straight.
constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};

}  // namespace

double NavigationFunction::costToGoal_m(int col, int row) const {
  const std::int64_t p = potential[static_cast<std::size_t>(row) * width + col];
  if (p == kUnreached) return std::numeric_limits<double>::infinity();
  return static_cast<double>(p) / kUnits * resolution_m;
}

NavigationFunction computeNavigationFunction(const CSpace& cs, Eigen::Vector2i goal, const WavefrontConfig& cfg) {
  checkCell(cs, goal, "goal");
  if (!(cfg.clearance_weight >= 0.0) || !(cfg.vision_weight >= 0.0) || !std::isfinite(cfg.clearance_weight) ||
      !std::isfinite(cfg.vision_weight))
    throw ConfigError("wavefront: clearance_weight and vision_weight must be finite and >= 0");
  if (cfg.clearance_weight > 0.0 &&
      !(cfg.preferred_clearance_m > 0.0 && cfg.preferred_clearance_m <= cs.config.clearance_cap_m + 1e-12))
    throw ConfigError("wavefront: preferred_clearance_m must be in (0, clearance_cap_m = " +
                      std::to_string(cs.config.clearance_cap_m) + "] when clearance_weight > 0");
  NavigationFunction nf;
  nf.width = cs.width;
  nf.height = cs.height;
  nf.resolution_m = cs.resolution_m;
  nf.goal = goal;
  nf.config = cfg;
  const int w = cs.width, h = cs.height;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  nf.potential.assign(n, NavigationFunction::kUnreached);
  nf.passable.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    nf.passable[i] = cs.plannable[i] && (cfg.allow_unknown || !cs.overlaps_unknown[i]);
  const bool uniform = cfg.clearance_weight == 0.0 && cfg.vision_weight == 0.0;
  nf.step_cost.assign(n, static_cast<std::uint32_t>(kUnits));
  nf.diag_cost.assign(n, static_cast<std::uint32_t>(kDiagUnits));
  std::uint32_t max_cost = static_cast<std::uint32_t>(kDiagUnits);
  if (!uniform) {
    for (std::size_t i = 0; i < n; ++i) {
      double factor = 1.0;
      if (cfg.clearance_weight > 0.0)
        factor += cfg.clearance_weight * std::max(0.0, 1.0 - cs.clearance_m[i] / cfg.preferred_clearance_m);
      if (cs.classes[i] != ConfigClass::VisionSafe) factor += cfg.vision_weight;
      const double sc = std::round(kUnits * factor), dc = std::round(kUnits * std::sqrt(2.0) * factor);
      if (dc > 1e8) throw ConfigError("wavefront: weights too large (a step would cost more than 1e5 cells)");
      nf.step_cost[i] = static_cast<std::uint32_t>(sc);
      nf.diag_cost[i] = static_cast<std::uint32_t>(dc);
      max_cost = std::max(max_cost, nf.diag_cost[i]);
    }
  }
  const std::size_t gi = static_cast<std::size_t>(goal.y()) * w + goal.x();
  if (!nf.passable[gi]) return nf;

  // Dial's bucket queue: costs are positive integers <= max_cost, so max_cost + 1 circular buckets.
  const std::size_t nb = static_cast<std::size_t>(max_cost) + 1;
  std::vector<std::vector<std::uint32_t>> buckets(nb);
  nf.potential[gi] = 0;
  buckets[0].push_back(static_cast<std::uint32_t>(gi));
  std::size_t pending = 1;
  std::vector<std::int64_t>& pot = nf.potential;
  const std::uint8_t* pass = nf.passable.data();
  for (std::int64_t cur = 0; pending > 0; ++cur) {
    auto& bucket = buckets[static_cast<std::size_t>(cur % static_cast<std::int64_t>(nb))];
    while (!bucket.empty()) {
      const std::uint32_t b = bucket.back();
      bucket.pop_back();
      --pending;
      if (pot[b] != cur) continue;  // stale entry
      const int bx = static_cast<int>(b % w), by = static_cast<int>(b / w);
      const std::int64_t into_straight = nf.step_cost[b], into_diag = nf.diag_cost[b];
      for (int k = 0; k < 8; ++k) {
        const int ax = bx + kDx[k], ay = by + kDy[k];
        if (ax < 0 || ay < 0 || ax >= w || ay >= h) continue;
        const std::size_t a = static_cast<std::size_t>(ay) * w + ax;
        if (!pass[a]) continue;
        // No corner cutting: both side cells of a diagonal move must be passable.
        if (k >= 4 && (!pass[static_cast<std::size_t>(by) * w + ax] || !pass[static_cast<std::size_t>(ay) * w + bx])) continue;
        const std::int64_t nd = cur + (k < 4 ? into_straight : into_diag);
        if (nd < pot[a]) {
          pot[a] = nd;
          buckets[static_cast<std::size_t>(nd % static_cast<std::int64_t>(nb))].push_back(static_cast<std::uint32_t>(a));
          ++pending;
        }
      }
    }
  }
  return nf;
}

PlanResult descend(const NavigationFunction& nf, Eigen::Vector2i start) {
  if (start.x() < 0 || start.y() < 0 || start.x() >= nf.width || start.y() >= nf.height)
    throw InputError("wavefront: start cell (" + std::to_string(start.x()) + ", " + std::to_string(start.y()) +
                     ") is outside the grid");
  PlanResult res;
  const int w = nf.width, h = nf.height;
  auto idx = [w](int x, int y) { return static_cast<std::size_t>(y) * w + x; };
  if (nf.potential[idx(start.x(), start.y())] == NavigationFunction::kUnreached) return res;
  res.reachable = true;
  Eigen::Vector2i cur = start;
  res.path.push_back(cur);
  double len_cells = 0.0;
  while (cur != nf.goal) {
    const std::int64_t here = nf.potential[idx(cur.x(), cur.y())];
    std::int64_t best = NavigationFunction::kUnreached;
    int best_k = -1;
    for (int k = 0; k < 8; ++k) {
      const int x = cur.x() + kDx[k], y = cur.y() + kDy[k];
      if (x < 0 || y < 0 || x >= w || y >= h) continue;
      const std::size_t a = idx(x, y);
      if (!nf.passable[a] || nf.potential[a] == NavigationFunction::kUnreached) continue;
      if (k >= 4 && (!nf.passable[idx(x, cur.y())] || !nf.passable[idx(cur.x(), y)])) continue;
      const std::int64_t v = nf.potential[a] + (k < 4 ? nf.step_cost[a] : nf.diag_cost[a]);
      if (v < best) {
        best = v;
        best_k = k;
      }
    }
    if (best_k < 0 || best != here)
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
