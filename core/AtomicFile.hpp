#pragma once
/// \file AtomicFile.hpp
/// Write a file so that readers see either nothing or the whole file: the data goes to a
/// temporary file beside the target, which is renamed over it only after a successful close.
///
/// Temporaries are named so that they can be recognised later, and only these two forms are ours:
///   - `NAME.tmp.PID.N`        (writeAtomically: beside NAME)
///   - `.NAME.tmp.PID.N.EXT`   (StagedOutputs: hidden, keeping NAME's extension EXT for writers
///                             that choose the format by extension; no EXT when NAME has none)
/// where PID is the writing process and N a counter. A process killed with SIGKILL leaves them
/// behind; removeStaleTemporaries() removes those whose process no longer exists.
///
/// Every error caused by the environment names its cause (strerror: "No space left on device",
/// "Permission denied", "File too large").
#include <cstddef>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace rangenav {

/// A temporary path beside `target`, unique to this process and call (`target.tmp.PID.N`).
std::string temporaryPathFor(const std::string& target);

/// Calls write(tmp_path) and renames tmp_path to target. If write throws, or the rename fails,
/// the temporary file is removed and the exception is passed on (IoError for the rename).
void writeAtomically(const std::string& target, const std::function<void(const std::string&)>& write);

/// Writes `bytes` to `target` atomically.
void writeFileAtomically(const std::string& target, const std::string& bytes);

/// Writes `bytes` to `path` directly (created or truncated; no temporary, no rename): what
/// writeFileAtomically does to its temporary. IoError "PATH: cannot open for writing (CAUSE)" or
/// "PATH: write failed (CAUSE)", e.g. "/dev/full: write failed (No space left on device)".
void writeFileBytes(const std::string& path, const std::string& bytes);

/// Reads a whole regular file. Throws InputError if it is missing, a directory or unreadable.
std::string readFile(const std::string& path);

/// Throws InputError unless `path` names an existing regular file.
void requireRegularFile(const std::string& path);

/// True when `file_name` (no directory) has one of the two temporary forms above; sets `pid`.
bool parseTemporaryName(const std::string& file_name, long& pid);

/// Removes the temporaries of ours (exactly the two forms above) in directory `dir` whose process
/// no longer exists (a concurrent process's temporaries stay, and so do this process's). Returns
/// how many were removed; a directory that cannot be read is skipped (0).
std::size_t removeStaleTemporaries(const std::string& dir);

/// For the last moments of a process ended by a signal: removes every temporary this process has
/// created and not yet renamed or removed (writeAtomically, StagedOutputs), waits for a
/// StagedOutputs::commit in progress to finish first (so its outputs still appear together), and
/// keeps every later writer from creating a temporary. Returns how many were removed. Call it
/// only right before _exit().
std::size_t removeTemporariesForExit() noexcept;

}  // namespace rangenav

namespace rangenav {

/// Several outputs of one command that appear together or not at all: stage(target) gives a
/// temporary path beside target (same extension, so format-by-extension writers still work);
/// commit() renames every staged file onto its target. Without commit() (an exception, an early
/// return) the destructor removes the temporaries, so a failed command leaves nothing behind.
class StagedOutputs {
public:
  StagedOutputs() = default;
  StagedOutputs(const StagedOutputs&) = delete;
  StagedOutputs& operator=(const StagedOutputs&) = delete;
  ~StagedOutputs();

  std::string stage(const std::string& target);
  void commit();
  /// `text` with every staged temporary's path replaced by its target's (for error messages: a
  /// user knows "out/scan.pcd", not "out/.scan.pcd.tmp.123.4.pcd").
  std::string withTargetNames(std::string text) const;

private:
  std::vector<std::pair<std::string, std::string>> files_;  // (temporary, target)
  bool committed_ = false;
};

}  // namespace rangenav
