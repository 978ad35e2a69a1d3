#pragma once
/// \file CloudFile.hpp
/// What `rangenav render` draws from a PCD file: the cloud (through io's readCloudPcd, which
/// checks the file) plus the optional per-point fields that io does not expose: `label`
/// (simulator truth, segmentations) and `rgb` / `rgba` (PCL's packed colour).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/Cloud.hpp"
#include "viz/Render.hpp"

namespace rangenav::viz {

struct CloudFile {
  OrganizedCloud cloud;
  bool has_intensity = false;                     ///< the file has an intensity field
  std::optional<std::vector<std::uint32_t>> label;  ///< per point, if the file has `label`
  std::optional<std::vector<Rgb8>> rgb;             ///< per point, if the file has `rgb` or `rgba`
};

/// Reads a cloud PCD (any encoding) with its label and colour fields. FormatError naming the
/// file for malformed files or a label/rgb field of an unusable type (label: any integer type;
/// rgb/rgba: one 4-byte value, B in the lowest byte as PCL packs it).
CloudFile readCloudFile(const std::string& path);

}  // namespace rangenav::viz
