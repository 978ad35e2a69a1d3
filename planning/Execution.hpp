#pragma once
/// \file Execution.hpp
/// Execution policy helpers of paper §3.2 (docs/camera-model.md §6): how far along a planned path the
/// robot may move, and where to go to image the unknown territory that blocks it.
/// Pure functions over a path and a classified configuration space.
#include <Eigen/Core>

#include <vector>

#include "mapping/Grid2D.hpp"
#include "planning/CSpace.hpp"

namespace rangenav {

/// Index of the first configuration of `path` that is illegal for path following, point (a) of
/// Fig. 6: its disc overlaps an Unknown cell (or its centre is Unknown), or it collides with an
/// obstacle. -1 when the whole path is legal. Throws InputError for a cell outside the grid.
int firstUnknownOverlap(const std::vector<Eigen::Vector2i>& path, const CSpace& cspace);

/// Walking back from index `a` (exclusive), the index of the farthest-ahead vision-safe
/// configuration, point (b) of Fig. 6; -1 when none of path[0 .. a-1] is vision safe.
int farthestVisionSafeBefore(const std::vector<Eigen::Vector2i>& path, const CSpace& cspace, int a);

struct ExecutionStep {
  int first_unknown_overlap = -1;  ///< (a): index into the path, -1 if the whole path is legal
  int move_to = -1;                ///< (b): index the robot may move to; the last index when (a) is -1;
                                   ///< -1 when no vision-safe configuration precedes (a)
};

/// (a) and (b) for a path.
ExecutionStep executionStep(const std::vector<Eigen::Vector2i>& path, const CSpace& cspace);

struct TemporaryGoalQuery {
  Eigen::Vector2i robot{0, 0};                ///< current robot cell (col, row)
  std::vector<Eigen::Vector2i> unknown;       ///< the unknown cells to be imaged
  std::vector<Eigen::Vector2i> path;          ///< the planned path; candidates must be off it
  double max_range_m = 8.0;                   ///< [m] sensor maximum range
};

struct TemporaryGoal {
  bool found = false;
  Eigen::Vector2i cell{0, 0};   ///< chosen temporary goal (col, row)
  double angle_rad = 0.0;       ///< [rad] triangulation angle at the unknown between robot and goal
  int visible_unknown = 0;      ///< number of query cells directly visible from the goal in range
};

/// The temporary-goal chooser (Fig. 7): among vision-safe cells not on the path from which at
/// least one query unknown cell is directly visible (CSpace.hpp line rule) at a distance in
/// (R_blind, max_range], the one with the greatest triangulation: the widest angle, at the
/// centroid of the query unknown cells, between the robot's cell centre and the candidate's.
/// Ties go to the candidate nearer the robot, then to the lower (row, col).
TemporaryGoal chooseTemporaryGoal(const Grid2D& grid, const CSpace& cspace, const TemporaryGoalQuery& query);

}  // namespace rangenav
