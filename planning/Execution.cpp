#include "planning/Execution.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_set>

#include "core/Error.hpp"

namespace rangenav {

namespace {
void checkInside(const CSpace& cs, const Eigen::Vector2i& c, const char* what) {
  if (!cs.inside(c.x(), c.y()))
    throw InputError(std::string("execution: ") + what + " cell (" + std::to_string(c.x()) + ", " + std::to_string(c.y()) +
                     ") is outside the grid");
}
}  // namespace

int firstUnknownOverlap(const std::vector<Eigen::Vector2i>& path, const CSpace& cs) {
  for (std::size_t i = 0; i < path.size(); ++i) {
    checkInside(cs, path[i], "path");
    if (!cs.followable(path[i].x(), path[i].y())) return static_cast<int>(i);
  }
  return -1;
}

int farthestVisionSafeBefore(const std::vector<Eigen::Vector2i>& path, const CSpace& cs, int a) {
  if (a > static_cast<int>(path.size())) throw InputError("execution: index (a) beyond the end of the path");
  for (int i = a - 1; i >= 0; --i) {
    checkInside(cs, path[static_cast<std::size_t>(i)], "path");
    if (cs.visionSafe(path[static_cast<std::size_t>(i)].x(), path[static_cast<std::size_t>(i)].y())) return i;
  }
  return -1;
}

ExecutionStep executionStep(const std::vector<Eigen::Vector2i>& path, const CSpace& cs) {
  ExecutionStep s;
  s.first_unknown_overlap = firstUnknownOverlap(path, cs);
  s.move_to = s.first_unknown_overlap < 0 ? static_cast<int>(path.size()) - 1
                                          : farthestVisionSafeBefore(path, cs, s.first_unknown_overlap);
  return s;
}

TemporaryGoal chooseTemporaryGoal(const Grid2D& grid, const CSpace& cs, const TemporaryGoalQuery& q) {
  if (grid.width != cs.width || grid.height != cs.height) throw InputError("execution: grid and CSpace sizes differ");
  if (!(q.max_range_m > 0.0)) throw InputError("execution: max_range_m must be positive");
  checkInside(cs, q.robot, "robot");
  TemporaryGoal best;
  if (q.unknown.empty()) return best;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  Eigen::Vector2i lo = q.unknown.front(), hi = q.unknown.front();
  for (const auto& u : q.unknown) {
    checkInside(cs, u, "unknown");
    centroid += u.cast<double>();
    lo = lo.cwiseMin(u);
    hi = hi.cwiseMax(u);
  }
  centroid /= static_cast<double>(q.unknown.size());
  // Only cells with an Empty 8-neighbour can be directly visible (the cell before the target on
  // the line is Empty), so the others need no line test.
  std::vector<Eigen::Vector2i> targets;
  for (const auto& u : q.unknown) {
    bool touches_empty = false;
    for (int dy = -1; dy <= 1 && !touches_empty; ++dy)
      for (int dx = -1; dx <= 1 && !touches_empty; ++dx)
        touches_empty = (dx || dy) && grid.inside(u.x() + dx, u.y() + dy) && grid.at(u.x() + dx, u.y() + dy) == Cell::Empty;
    if (touches_empty) targets.push_back(u);
  }
  std::unordered_set<long long> on_path;
  for (const auto& p : q.path) on_path.insert(static_cast<long long>(p.y()) * cs.width + p.x());

  const double res = cs.resolution_m;
  const double blind2 = std::pow(cs.config.blind_radius_m / res, 2) + 1e-9;
  const double range_c = q.max_range_m / res, range2 = range_c * range_c + 1e-9;
  const int m = static_cast<int>(std::ceil(range_c));
  const Eigen::Vector2d robot = q.robot.cast<double>();
  double best_dist2 = 0.0;
  for (int row = std::max(0, lo.y() - m); row <= std::min(cs.height - 1, hi.y() + m); ++row) {
    for (int col = std::max(0, lo.x() - m); col <= std::min(cs.width - 1, hi.x() + m); ++col) {
      if (!cs.visionSafe(col, row) || on_path.count(static_cast<long long>(row) * cs.width + col)) continue;
      int seen = 0;
      for (const auto& u : targets) {
        const double d2 = std::pow(u.x() - col, 2) + std::pow(u.y() - row, 2);
        if (d2 <= blind2 || d2 > range2) continue;
        if (directlyVisible(grid, Eigen::Vector2i(col, row), u)) ++seen;
      }
      if (seen == 0) continue;
      const Eigen::Vector2d to_robot = robot - centroid, to_cand = Eigen::Vector2d(col, row) - centroid;
      const double nr = to_robot.norm(), nc = to_cand.norm();
      const double angle = (nr == 0.0 || nc == 0.0) ? 0.0 : std::acos(std::clamp(to_robot.dot(to_cand) / (nr * nc), -1.0, 1.0));
      const double dist2 = (Eigen::Vector2d(col, row) - robot).squaredNorm();
      const bool better = !best.found || angle > best.angle_rad + 1e-12 ||
                          (std::abs(angle - best.angle_rad) <= 1e-12 && dist2 < best_dist2);
      if (better) {
        best.found = true;
        best.cell = Eigen::Vector2i(col, row);
        best.angle_rad = angle;
        best.visible_unknown = seen;
        best_dist2 = dist2;
      }
    }
  }
  return best;
}

}  // namespace rangenav
