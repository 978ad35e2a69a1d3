#pragma once
/// \file Paths.hpp
/// File names and output directories: the one home of the stem rule ({stem} in pipelines, the
/// PGM beside a ROS map YAML, the .intensity.pgm beside a range image) and of creating output
/// directories so that a failed command leaves none of them behind.
#include <string>
#include <vector>

namespace rangenav {

/// The file name without its directory and last extension: "dir/a.b.pgm" -> "a.b",
/// "dir/scan" -> "scan", "dir/.hidden" -> ".hidden" (a leading dot is not an extension).
std::string stemOf(const std::string& path);

/// The path without its last extension: "dir/a.b.pgm" -> "dir/a.b"; unchanged when the file name
/// has none ("dir.d/scan", ".hidden").
std::string withoutExtension(const std::string& path);

/// The directory part of a path: "dir/sub/a.pcd" -> "dir/sub", "a.pcd" -> ".", "/a" -> "/".
std::string directoryOf(const std::string& path);

/// The file name without its directory: "dir/sub/a.pcd" -> "a.pcd".
std::string baseName(const std::string& path);

/// The file name's last extension with its dot, as written: "dir/a.b.PCD" -> ".PCD"; "" when it
/// has none ("dir.d/scan", ".hidden").
std::string extensionOf(const std::string& path);

/// `path` taken relative to the directory of `anchor_file` (a manifest, a map YAML naming its
/// image): "maps/office.yaml" + "office.pgm" -> "maps/office.pgm". Absolute and empty paths, and
/// anchors without a directory, leave `path` as it is.
std::string resolveBeside(const std::string& anchor_file, const std::string& path);

/// Output directories a command creates. make(dir) creates `dir` and any missing parents (IoError
/// naming the directory and the cause, e.g. "Permission denied", "Not a directory"); the ones it
/// created are removed again by the destructor, innermost first, unless keep() was called, and
/// only when they hold nothing but stale temporaries of ours (see removeStaleTemporaries), so a
/// failed command leaves no directory it made and never removes anything else.
class CreatedDirectories {
public:
  CreatedDirectories() = default;
  explicit CreatedDirectories(const std::string& dir) { make(dir); }
  CreatedDirectories(const CreatedDirectories&) = delete;
  CreatedDirectories& operator=(const CreatedDirectories&) = delete;
  ~CreatedDirectories();

  void make(const std::string& dir);
  /// The command succeeded: keep every directory.
  void keep() { created_.clear(); }
  /// Directories created so far, outermost first.
  const std::vector<std::string>& created() const { return created_; }

private:
  std::vector<std::string> created_;
};

}  // namespace rangenav
