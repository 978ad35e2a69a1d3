#pragma once
/// \file CalibrationDataSet.hpp
/// A complete synthetic calibration data set made with the simulator for a known true camera
/// (`rangenav simulate-calibration`): what a user would collect with a real scanner, plus the
/// manifests of every step, so that the calibration chain (docs/calibration.md) can be run and
/// checked against the truth.
///
///   - plane images: a 2 m x 2 m board (2 cm thick) perpendicular to the centre ray at
///     `distances` distances from just beyond the standoff to 0.5 m short of the ambiguity
///     interval, 4 images each, with planted outliers (every image at one distance 8 cm farther
///     than its z_m, one image 15 cm farther, one image tilted 20 deg);
///   - the built-in `target-board` scene (intensity supersampled 4x), its survey (noise
///     `survey_sigma_m` per axis), approximate integer pixel positions (approx.csv) and measured
///     positions with ranges (targets.csv: truth + `pixel_sigma_px` and range noise). A target
///     whose `target_window_px` window does not fit the image is still listed; approx.csv marks
///     it with a '#' line (`calibrate targets` leaves it out);
///   - two validation scenes (calibration-room, validation-boxes) with seed pixels of their
///     planar surfaces and the known angles between them;
///   - the manifests range.yaml, refine.yaml and validation.yaml (written by Manifest.hpp's
///     writers, read back by its parsers).
/// Plain computation: images go to a sink, text files are returned; nothing is written here.
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "camera/ScannerModel.hpp"
#include "core/Progress.hpp"
#include "core/RangeImage.hpp"
#include "sim/Scene.hpp"
#include "sim/Simulator.hpp"

namespace rangenav {

struct CalibrationDataSetOptions {
  std::uint64_t seed = 1;           ///< seed of every noise source
  double noise_m = 0.002;           ///< range noise sigma [m]
  double survey_sigma_m = 0.001;    ///< survey noise sigma per axis [m]
  double pixel_sigma_px = 0.1;      ///< noise of the target pixel positions in targets.csv [px]
  int distances = 14;               ///< plane distances (4 images each), 12..40
  std::string start_model = "perceptron5000-paper";  ///< the starting model as the manifests name it
  int target_window_px = 21;        ///< window of `calibrate targets` (marks targets it cannot fit) [px]
  /// The target board is moved by a seeded uniform offset in [-board_jitter_m, board_jitter_m]
  /// across the view (x and y of the scanner frame) [m]. 0 keeps the built-in pose. A few pixels'
  /// worth (centimetres) changes every target's sub-pixel phase from seed to seed, as re-placing
  /// a real board does; with a fixed pose the centre-finding errors of the phases repeat in every
  /// data set and a Monte Carlo over seeds cannot see them.
  double board_jitter_m = 0.0;
  int threads = 2;                  ///< ray-casting threads
};

/// Throws InputError naming the option when a value is out of range.
void validate(const CalibrationDataSetOptions& o);

/// A text file of the data set.
struct DataSetFile {
  std::string path;   ///< relative to the data set's folder
  std::string text;
};

/// A target of the board whose refinement window does not fit the image.
struct BorderTarget {
  std::string id;
  double row = 0.0, col = 0.0;  ///< true pixel position [px]
};

struct CalibrationDataSet {
  int distances = 0;
  double z_first_m = 0.0, z_last_m = 0.0;   ///< nearest and farthest plane distance [m]
  int blunder_distance = 0, bumped_distance = 0, tilted_distance = 0;  ///< 0-based distance indices of the outliers
  std::vector<std::string> images;          ///< every image given to the sink, in order (relative paths)
  std::size_t targets = 0;                  ///< targets in view (targets.csv)
  std::vector<BorderTarget> border_targets; ///< of those, the ones marked in approx.csv
  std::size_t validation_scenes = 0;
  Eigen::Vector2d board_offset_m = Eigen::Vector2d::Zero();  ///< the board's x, y offset (board_jitter_m) [m]
  std::vector<DataSetFile> files;           ///< manifests, CSVs, scene copies (not the models)
};

/// Receives each image of the data set with its path relative to the data set's folder
/// (planes/plane_01_a.pcd, targets/board.range, validation/room.range, ...).
using DataSetImageSink = std::function<void(const std::string& path, const RangeImage& image)>;

/// Simulates the data set of the camera `truth`. Throws InputError for bad options or a camera
/// whose standoff and ambiguity interval leave no room for plane distances, DegenerateError when
/// fewer than 6 targets of the board are in view.
/// `progress` is called after each image is given to the sink (total: 4 per distance, the target
/// board and the validation scenes).
CalibrationDataSet simulateCalibrationDataSet(const ScannerParams& truth, const CalibrationDataSetOptions& options,
                                              const DataSetImageSink& sink, const ProgressCallback& progress = {});

/// Seed pixels of the planar surfaces `labels` of a simulated image: for every surface with at
/// least `min_pixels` valid pixels, the pixel nearest its pixel centroid whose (2 half + 1)^2
/// window is all that surface and all valid. Surfaces without such a pixel are left out.
std::vector<std::pair<std::uint32_t, std::pair<int, int>>> seedPixels(const SimResult& sim,
                                                                      const std::vector<std::uint32_t>& labels,
                                                                      std::size_t min_pixels, int half);

/// A readable name of a surface label: "box10-px" (box id, face), "plane-1", ...
std::string surfaceName(const Scene& scene, std::uint32_t label);

}  // namespace rangenav
