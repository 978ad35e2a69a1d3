#pragma once
/// \file Stages.hpp
/// Factories of the built-in stages (the implementations live in the stages_*.cpp files; the
/// registry in Registry.cpp lists them).
#include <memory>

#include "pipeline/Stage.hpp"

namespace rangenav::stages {

std::unique_ptr<Stage> makeRangeReader();      ///< readers.range
std::unique_ptr<Stage> makePcdReader();        ///< readers.pcd
std::unique_ptr<Stage> makeMedian();           ///< filters.median
std::unique_ptr<Stage> makeRangeGate();        ///< filters.range_gate
std::unique_ptr<Stage> makeProject();          ///< filters.project
std::unique_ptr<Stage> makeVoxel();            ///< filters.voxel
std::unique_ptr<Stage> makeOutliers();         ///< filters.outliers
std::unique_ptr<Stage> makeCrop();             ///< filters.crop
std::unique_ptr<Stage> makeTransform();        ///< filters.transform
std::unique_ptr<Stage> makePlanes();           ///< filters.planes
std::unique_ptr<Stage> makePcdWriter();        ///< writers.pcd
std::unique_ptr<Stage> makeSummaryWriter();    ///< writers.summary
std::unique_ptr<Stage> makeSnapshotWriter();   ///< writers.snapshot
std::unique_ptr<Stage> makeOccupancy();        ///< mapping.occupancy
std::unique_ptr<Stage> makePlan();             ///< planning.plan
std::unique_ptr<Stage> makeGridWriter();       ///< writers.grid

}  // namespace rangenav::stages
