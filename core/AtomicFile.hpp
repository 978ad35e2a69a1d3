#pragma once
/// \file AtomicFile.hpp
/// Write a file so that readers see either nothing or the whole file: the data goes to a
/// temporary file beside the target, which is renamed over it only after a successful close.
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace rangenav {

/// A temporary path beside `target`, unique to this process and call.
std::string temporaryPathFor(const std::string& target);

/// Calls write(tmp_path) and renames tmp_path to target. If write throws, or the rename fails,
/// the temporary file is removed and the exception is passed on (IoError for the rename).
void writeAtomically(const std::string& target, const std::function<void(const std::string&)>& write);

/// Writes `bytes` to `target` atomically.
void writeFileAtomically(const std::string& target, const std::string& bytes);

/// Reads a whole regular file. Throws InputError if it is missing, a directory or unreadable.
std::string readFile(const std::string& path);

/// Throws InputError unless `path` names an existing regular file.
void requireRegularFile(const std::string& path);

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

private:
  std::vector<std::pair<std::string, std::string>> files_;  // (temporary, target)
  bool committed_ = false;
};

}  // namespace rangenav
