#pragma once
/// \file PclDetail.hpp
/// Internal to rangenav_io (includes PCL): the one field lookup and the one typed decoder that
/// every PCL-read format (PCD, PLY) goes through.
#include <pcl/PCLPointCloud2.h>

#include <string>

#include "core/RangeImage.hpp"
#include "io/CloudIO.hpp"

namespace rangenav::io_detail {

/// The single-valued field `name` of `cloud` (nullptr if absent), checked to lie inside the
/// point record. FormatError naming `path` for COUNT != 1 or a field outside the record.
const pcl::PCLPointField* pclField(const pcl::PCLPointCloud2& cloud, const std::string& name, const std::string& path);
/// The SampleType of a PCL datatype; FormatError for anything else.
SampleType sampleTypeOf(const pcl::PCLPointField& f, const std::string& path);
/// PCL datatype of a SampleType.
std::uint8_t pclType(SampleType t);

/// Decodes x, y, z, intensity (and with the option, label and rgb) of every point of `cloud`.
/// Keeps width x height as rows x cols. FormatError naming `path` when x, y or z is missing, the
/// data is shorter than width x height points, or (with label_and_colour) a label/rgb field has
/// an unusable type or value. Sets data.cloud, has_intensity, fields, label, rgb.
void decodeCloud(const pcl::PCLPointCloud2& cloud, const std::string& path, const CloudReadOptions& options,
                 CloudFileData& data);

/// The readers of each cloud format (io/PcdIO.cpp, io/CloudFile.cpp): fill `data` from the file.
void readPcdCloud(const std::string& path, const CloudReadOptions& options, CloudFileData& data);
/// `head`: the file's first bytes (its header), already read to detect the format.
void readPlyCloud(const std::string& path, const std::string& head, const CloudReadOptions& options, CloudFileData& data);
void readXyzCloud(const std::string& path, const CloudReadOptions& options, CloudFileData& data);

}  // namespace rangenav::io_detail
