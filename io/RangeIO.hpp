#pragma once
/// \file RangeIO.hpp
/// Reading and writing raw range images: USF SegComp Perceptron (.range/.usf), organized PCD
/// with a `range` field (.pcd) and binary PGM (.pgm). Readers detect the format by content;
/// writers pick it from the extension and write atomically. Every reader and writer is
/// bit-exact: write -> read gives the same buffers, read (our file) -> write gives the same bytes.
///
/// Invalid pixels: the reader sets valid = 0 and keeps the raw stored value in `range`
/// (`invalid_value`, or NaN/inf for float PCD types). Writers store invalid pixels as
/// `invalid_value` (integer samples) or NaN (float samples; a non-finite range is kept as is).
#include <optional>
#include <string>

#include "core/RangeImage.hpp"
#include "io/PcdEncoding.hpp"

namespace rangenav {

enum class RangeFormat { Usf, Pcd, Pgm };

/// "usf" | "pcd" | "pgm".
std::string toString(RangeFormat f);

struct RangeReadOptions {
  /// Integer samples (USF, PGM, integer PCD types) equal to this raw value mean "no return".
  /// std::nullopt = every integer sample is valid. Float PCD samples: NaN/inf mean no return.
  std::optional<double> invalid_value = 0.0;  ///< [range units]
  /// PGM only: take the intensity channel from `<stem>.intensity.pgm` beside the file when that
  /// file exists (PGM has one channel; `simulate -o x.pgm` writes the intensity there). It must
  /// have the same size; its samples are all valid.
  bool intensity_beside_pgm = false;
};

/// "dir/a.pgm" -> "dir/a.intensity.pgm" (the intensity image beside a PGM range image).
std::string intensityPgmBeside(const std::string& pgm_path);

struct RangeWriteOptions {
  /// Raw value written for invalid pixels in integer formats; a valid pixel equal to it is an
  /// error (it would read back as invalid). std::nullopt: invalid pixels are an error.
  std::optional<double> invalid_value = 0.0;  ///< [range units]
  PcdEncoding encoding = PcdEncoding::BinaryCompressed;  ///< PCD only
};

/// Format of the file at `path`, from its first bytes (not its name). Throws InputError for a
/// missing file or a directory, FormatError("<file>: unknown format ...") otherwise.
RangeFormat detectRangeFormat(const std::string& path);
/// .range/.usf -> Usf, .pcd -> Pcd, .pgm -> Pgm (case-insensitive); else InputError.
RangeFormat rangeFormatFromExtension(const std::string& path);

/// Reads any supported format (detected by content).
RangeImage readRangeImage(const std::string& path, const RangeReadOptions& options = {});
/// Writes in the format named by the extension of `path`, atomically.
void writeRangeImage(const std::string& path, const RangeImage& image, const RangeWriteOptions& options = {});

/// USF SegComp Perceptron: 10 text header lines (`rows: N`, `cols: M`, 8 free lines), an empty
/// line, then rows*cols big-endian 32-bit words; range = word & 4095, intensity = word >> 12.
/// The writer needs integer ranges in [0, 4095] and integer intensities in [0, 2^20).
RangeImage readUsf(const std::string& path, const RangeReadOptions& options = {});
void writeUsf(const std::string& path, const RangeImage& image, const RangeWriteOptions& options = {});

/// Binary PGM (P5), 8-bit (maxval < 256) or 16-bit big-endian samples. PGM has no intensity
/// channel: the writer does not store image.intensity. The writer uses maxval 255 if every
/// stored value is <= 255, else 65535.
RangeImage readPgm(const std::string& path, const RangeReadOptions& options = {});
void writePgm(const std::string& path, const RangeImage& image, const RangeWriteOptions& options = {});

/// Organized PCD (WIDTH = cols, HEIGHT = rows > 1 unless cols = 1) with a `range` field and
/// an optional `intensity` field of any numeric PCD type; the types are recorded in
/// image.range_type / image.intensity_type and written back unchanged.
RangeImage readRangePcd(const std::string& path, const RangeReadOptions& options = {});
void writeRangePcd(const std::string& path, const RangeImage& image, const RangeWriteOptions& options = {});

}  // namespace rangenav
