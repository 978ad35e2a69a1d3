#pragma once
/// \file CloudIO.hpp
/// Calibrated clouds and simulator ground truth as organized PCD files (pcl::PointXYZI /
/// pcl::PointXYZL fields, WIDTH = cols, HEIGHT = rows, NaN where invalid), and a JSON summary
/// of any file rangenav reads.
#include <cstdint>
#include <string>
#include <vector>

#include "core/Cloud.hpp"
#include "io/PcdEncoding.hpp"
#include "io/RangeIO.hpp"

namespace rangenav {

/// Fields x y z intensity (F4), is_dense false. Written atomically.
void writeCloudPcd(const std::string& path, const OrganizedCloud& cloud,
                   PcdEncoding encoding = PcdEncoding::BinaryCompressed);

/// Reads a PCD with numeric fields x, y, z (required) and intensity (optional; NaN if absent).
OrganizedCloud readCloudPcd(const std::string& path);

/// Simulator ground truth: per pixel the true x, y, z [m] (NaN where no surface; the
/// intensity of `xyz` is ignored) and a surface label (U4). Fields x y z label.
void writeTruthPcd(const std::string& path, const OrganizedCloud& xyz, const std::vector<std::uint32_t>& label,
                   PcdEncoding encoding = PcdEncoding::BinaryCompressed);

/// JSON text for `rangenav info FILE`: {file, kind: "range image"|"cloud", format, rows, cols,
/// valid_pixels, ...}; range images add range_min/range_max [raw units, null if no valid
/// pixel], range_type, has_intensity; clouds add bounding_box {min:[x,y,z], max:[x,y,z]} [m]
/// of the finite points (null if none); PCD files add encoding.
std::string describeFile(const std::string& path, const RangeReadOptions& options = {});

}  // namespace rangenav
