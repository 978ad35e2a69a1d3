#pragma once
/// \file CloudIO.hpp
/// Point-cloud files: PCD (what rangenav writes by default: organized, pcl::PointXYZI /
/// pcl::PointXYZL fields, WIDTH = cols, HEIGHT = rows, NaN where invalid), PLY (ascii and
/// binary) and plain-text XYZ/ASC. Readers detect the format by content, writers pick it from
/// the extension (or an explicit format) and write atomically. Also a JSON summary of any file
/// rangenav reads, and a header-only look at a file's kind.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/Cloud.hpp"
#include "io/PcdEncoding.hpp"
#include "io/RangeIO.hpp"

namespace rangenav {

enum class CloudFormat { Pcd, Ply, Xyz };

/// "pcd" | "ply" | "xyz".
std::string toString(CloudFormat f);
/// "pcd" | "ply" | "xyz" | "asc" (case-insensitive); anything else throws InputError naming `what`.
CloudFormat cloudFormatFromString(const std::string& name, const std::string& what = "--format");
/// .pcd -> Pcd, .ply -> Ply, .xyz/.asc/.txt -> Xyz (case-insensitive); std::nullopt without an
/// extension; InputError for any other extension.
std::optional<CloudFormat> cloudFormatFromExtension(const std::string& path);

/// What to do with invalid points (NaN x, y or z) when writing.
enum class InvalidPoints {
  Keep,  ///< write them as NaN; an organized cloud stays organized (WIDTH x HEIGHT)
  Drop,  ///< leave them out; the file holds an unorganized list of the valid points
};
/// "nan" -> Keep, "drop" -> Drop; InputError naming `what` otherwise.
InvalidPoints invalidPointsFromString(const std::string& name, const std::string& what = "--invalid");
/// "nan" | "drop".
std::string toString(InvalidPoints p);
/// The default of a format: PCD keeps NaN (organized clouds stay organized); PLY and XYZ drop
/// invalid points, because the tools that read them (CloudCompare, MeshLab) turn NaN into (0, 0, 0)
/// or refuse the file.
InvalidPoints defaultInvalidPoints(CloudFormat f);

struct CloudWriteOptions {
  /// std::nullopt: from the extension of the path (InputError when it has none or an unknown one).
  std::optional<CloudFormat> format;
  /// PCD: the DATA encoding. PLY: Ascii writes `format ascii 1.0`, anything else
  /// `format binary_little_endian 1.0`. XYZ is always text.
  PcdEncoding encoding = PcdEncoding::BinaryCompressed;
  /// std::nullopt: defaultInvalidPoints(format).
  std::optional<InvalidPoints> invalid;
};

/// What a cloud writer did, for the command's output and JSON results.
struct CloudWriteResult {
  CloudFormat format = CloudFormat::Pcd;
  InvalidPoints invalid = InvalidPoints::Keep;
  std::size_t points_written = 0;
  std::size_t invalid_dropped = 0;  ///< invalid points left out (Drop)
  bool organized = false;           ///< the file keeps rows x cols
};

/// Writes x y z intensity (F4) and, with `label`, a U4 label per point (simulator truth).
/// PCD always has the intensity field; PLY and XYZ only when some written point has a finite
/// intensity. XYZ files start with a `// x y z intensity` line naming the columns (CloudCompare
/// skips `//` lines). Throws InputError for an unknown extension or a bad cloud.
CloudWriteResult writeCloud(const std::string& path, const OrganizedCloud& cloud, const CloudWriteOptions& options = {},
                            const std::vector<std::uint32_t>* label = nullptr);

/// Fields x y z intensity (F4), is_dense false, organized, NaN kept. Written atomically.
void writeCloudPcd(const std::string& path, const OrganizedCloud& cloud,
                   PcdEncoding encoding = PcdEncoding::BinaryCompressed);

/// Simulator ground truth: per pixel the true x, y, z [m] (NaN where no surface; the
/// intensity of `xyz` is ignored) and a surface label (U4). Fields x y z label.
void writeTruthPcd(const std::string& path, const OrganizedCloud& xyz, const std::vector<std::uint32_t>& label,
                   PcdEncoding encoding = PcdEncoding::BinaryCompressed);

/// Everything rangenav uses from a cloud file, decoded once.
struct CloudFileData {
  CloudFormat format = CloudFormat::Pcd;
  std::string encoding;             ///< "ascii" | "binary" | "binary_compressed" (PCD),
                                    ///< "ascii" | "binary_little_endian" | "binary_big_endian" (PLY), "text" (XYZ)
  std::vector<std::string> fields;  ///< field / property / column names in file order
  OrganizedCloud cloud;             ///< x, y, z and intensity (NaN when the file has none)
  bool has_intensity = false;       ///< the file has an intensity field
  /// Per point, if the file has `label` and the reader was asked for it (any integer type >= 0).
  std::optional<std::vector<std::uint32_t>> label;
  /// Per point 0xRRGGBB, if the file has `rgb` / `rgba` (PCL's packed colour; PLY red, green, blue)
  /// and the reader was asked for it.
  std::optional<std::vector<std::uint32_t>> rgb;
};

struct CloudReadOptions {
  /// Also decode `label` and `rgb`/`rgba`; a field of an unusable type is then a FormatError
  /// (label: non-negative integers; rgb/rgba: one 4-byte value).
  bool label_and_colour = false;
};

/// Reads a PCD (any encoding, organized or not), PLY (ascii or binary, through pcl::PLYReader;
/// organized when it carries `obj_info num_cols` / `num_rows`) or XYZ text file, detected by
/// content. The file is read once. x, y, z are required. Throws InputError for a missing file,
/// FormatError naming the file for anything malformed.
CloudFileData readCloudFile(const std::string& path, const CloudReadOptions& options = {});
/// readCloudFile(path).cloud.
OrganizedCloud readCloud(const std::string& path);
/// Reads a PCD with numeric fields x, y, z (required) and intensity (optional; NaN if absent).
OrganizedCloud readCloudPcd(const std::string& path);

/// A look at a file's header: what it is, without reading its data.
struct FileProbe {
  enum class Kind { RangeImage, Cloud } kind = Kind::Cloud;
  std::string format;               ///< "usf" | "pgm" | "pcd" | "ply" | "xyz"
  std::string encoding;             ///< as in CloudFileData; "" for USF and PGM
  std::vector<std::string> fields;  ///< PCD fields, PLY vertex properties, XYZ named columns (if named)
};
/// Reads the header only (at most the first 64 KiB). Throws InputError for a missing file,
/// FormatError("<file>: unknown format ...") for a file of no known format, or a PCD with
/// neither a range field nor x, y, z.
FileProbe probeFile(const std::string& path);

/// JSON object for `rangenav info FILE`: {file, kind: "range image"|"cloud", format, rows, cols,
/// valid_pixels, ...}; range images add range_min/range_max [raw units, null if no valid
/// pixel], range_type, has_intensity (and intensity_file when the intensity came from a
/// `<stem>.intensity.pgm` beside a PGM); clouds add bounding_box {min:[x,y,z], max:[x,y,z]}
/// [m] of the finite points (null if none) and fields; PCD and PLY files add encoding.
/// `name` is what the "file" key says (the path when empty). With `stats`, a last key "stats"
/// holds per field {count, invalid, min, max, mean} (min/max/mean null when count is 0): range
/// images `range` [raw units] over the pixels with a return (invalid: pixels without one) and
/// `intensity` when present; clouds `x`, `y`, `z` [m] and `intensity` when the file has it
/// (invalid: NaN or infinite values).
std::string describeFile(const std::string& path, const RangeReadOptions& options = {}, const std::string& name = "",
                         bool stats = false);

}  // namespace rangenav
