#pragma once
/// \file Wavefront.hpp
/// Barraquand-Latombe NF1 wavefront planner on a classified configuration space (paper §3.1,
/// ref. [6]), extended with the paper's two favoured criteria as user weights.
///
/// - The wavefront spreads from the goal over plannable cells (unknown overlap allowed unless
///   `allow_unknown` is false), 8-connected, without corner cutting: a diagonal move needs both
///   side cells plannable too.
/// - Cost of a move from cell a into neighbour b: step length x (1 + clearance_weight * max(0, 1 -
///   clearance(b) / preferred_clearance_m) + vision_weight * [b not vision safe]).
///   With both weights 0 the potential is the plain NF1 in octile distances (straight step 1,
///   diagonal step sqrt 2, in integer units of 1/1000 cell: 1000 and 1414), computed exactly
///   with a bucket queue whose buckets are one straight step wide (Dinitz: every step costs at
///   least that much, so the order inside a bucket does not matter), each bucket split by the
///   move that reached the cell; it is the octile shortest-path distance to the goal. With
///   weights, the same bucket rule with per-cell step costs.
/// - Path extraction: steepest descent from the start, each step to the neighbour minimising
///   potential(nb) + cost(cell -> nb), which strictly decreases the potential down to the goal.
#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "planning/CSpace.hpp"

namespace rangenav {

struct WavefrontConfig {
  double clearance_weight = 0.0;       ///< extra cost per metre at zero clearance [dimensionless, >= 0]
  double preferred_clearance_m = 0.0;  ///< [m] clearance below which the clearance cost rises (<= cap)
  double vision_weight = 0.0;          ///< extra cost per metre in non-vision-safe cells [dimensionless, >= 0]
  bool allow_unknown = true;           ///< plan through configurations overlapping unknown cells
};

/// The navigation function: potential of every cell (cost to the goal). The arrays are padded by
/// a one-cell border that is never passable (index with paddedIndex()).
struct NavigationFunction {
  using Potential = std::uint32_t;
  static constexpr Potential kUnreached = UINT32_MAX;
  static constexpr std::int64_t kUnitsPerCell = 1000;  ///< potential units per straight step
  static constexpr std::int64_t kUnitsPerDiagonal = 1414;  ///< round(1000 sqrt 2)
  int width = 0;
  int height = 0;
  int stride = 0;                       ///< width + 2
  double resolution_m = 0.05;           ///< [m]
  Eigen::Vector2i goal{0, 0};           ///< goal cell (col, row)
  WavefrontConfig config;
  std::vector<Potential> potential;     ///< [units, weighted] per padded cell; kUnreached if unreachable
  std::vector<std::uint32_t> step_cost; ///< [units] cost of a straight step into each padded cell (empty: 1000)
  std::vector<std::uint32_t> diag_cost; ///< [units] cost of a diagonal step into each padded cell (empty: 1414)
  std::vector<std::uint8_t> passable;   ///< 1: the wavefront may enter the padded cell

  std::size_t paddedIndex(int col, int row) const {
    return static_cast<std::size_t>(row + 1) * static_cast<std::size_t>(stride) + static_cast<std::size_t>(col + 1);
  }
  Potential potentialAt(int col, int row) const { return potential[paddedIndex(col, row)]; }
  bool reached(int col, int row) const { return potentialAt(col, row) != kUnreached; }
  /// Weighted cost [m] from the cell to the goal (infinity if unreachable).
  double costToGoal_m(int col, int row) const;
  std::uint32_t straightCostInto(std::size_t padded) const {
    return step_cost.empty() ? static_cast<std::uint32_t>(kUnitsPerCell) : step_cost[padded];
  }
  std::uint32_t diagonalCostInto(std::size_t padded) const {
    return diag_cost.empty() ? static_cast<std::uint32_t>(kUnitsPerDiagonal) : diag_cost[padded];
  }
};

struct PlanResult {
  bool reachable = false;              ///< a path exists from start to goal
  std::vector<Eigen::Vector2i> path;   ///< cells (col, row) from start to goal inclusive
  double length_m = 0.0;               ///< [m] geometric length of the path
  double cost = 0.0;                   ///< weighted length [m] (= length_m when both weights are 0)
};

/// Computes the wavefront from `goal`. Throws InputError if the goal is outside the grid,
/// ConfigError on negative weights or a preferred clearance above the CSpace clearance cap.
/// An unplannable goal gives a function that reaches nothing. Throws Error if a weighted
/// potential would exceed 32 bits.
NavigationFunction computeNavigationFunction(const CSpace& cspace, Eigen::Vector2i goal, const WavefrontConfig& config = {});
/// The same into `out`, reusing its memory (for repeated replanning).
void computeNavigationFunction(const CSpace& cspace, Eigen::Vector2i goal, const WavefrontConfig& config,
                               NavigationFunction& out);

/// Steepest descent from `start`; reachable false (empty path) if the start is not reached.
PlanResult descend(const NavigationFunction& nf, Eigen::Vector2i start);

/// computeNavigationFunction + descend.
PlanResult planWavefront(const CSpace& cspace, Eigen::Vector2i start, Eigen::Vector2i goal, const WavefrontConfig& config = {});

/// Exact octile shortest path (A*, straight 1, diagonal sqrt 2, no corner cutting) over the cells
/// with passable[i] != 0 on a width x height grid. `cost` is left equal to length_m.
PlanResult shortestPathOctile(const std::vector<std::uint8_t>& passable, int width, int height, double resolution_m,
                              Eigen::Vector2i start, Eigen::Vector2i goal);
/// The same over the plannable cells of `cspace` (full knowledge: classify the true map first);
/// with allow_unknown false, over the followable cells only.
PlanResult shortestPathOctile(const CSpace& cspace, Eigen::Vector2i start, Eigen::Vector2i goal, bool allow_unknown = true);

}  // namespace rangenav
