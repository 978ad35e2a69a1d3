#pragma once
/// \file CloudFileIO.hpp
/// Point clouds in PLY (pcl::PLYReader): x, y, z and intensity (NaN when absent) of any numeric type.
#include <string>

#include "core/Cloud.hpp"

namespace rangenav {

/// True if `head` (the first bytes of a file) starts like a PLY file ("ply" + newline).
bool looksLikePly(const std::string& head);

/// Reads a PLY cloud (ascii or binary). Keeps PCL's width x height (organized if the file says so).
/// Throws FormatError naming the file when it cannot be read or lacks x, y, z.
OrganizedCloud readPlyCloud(const std::string& path);

}  // namespace rangenav
