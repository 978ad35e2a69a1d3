#pragma once
/// \file CliFiles.hpp
/// `-` for standard input and output, as Unix tools do. Readers detect formats by content and
/// some seek, so standard input (or any pipe, /dev/stdin, a process substitution) is first
/// copied to a temporary file; an output `-` is written to a temporary file and copied to
/// standard output once complete, so a failed command writes nothing there.
#include <string>

namespace rangenav::cli {

/// A file a verb reads: `arg` itself when it is a regular file (or missing: the readers say so),
/// else a temporary copy of the stream (`-` = standard input), removed by the destructor.
class InputFile {
public:
  explicit InputFile(const std::string& arg);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  const std::string& path() const { return path_; }  ///< what the readers open
  const std::string& name() const { return name_; }  ///< what messages say: the argument
  bool copied() const { return !tmp_.empty(); }

  /// Calls fn(path()) and rethrows any rangenav error with the temporary's name replaced by name().
  template <class F>
  auto read(F&& fn) const -> decltype(fn(std::string())) {
    try {
      return fn(path_);
    } catch (...) {
      rethrowNamed();
    }
  }

private:
  [[noreturn]] void rethrowNamed() const;
  std::string name_, path_, tmp_;
};

/// A file a verb writes: `arg` itself, or for `-` a temporary file whose content commit()
/// copies to standard output (and which the destructor removes).
class OutputFile {
public:
  explicit OutputFile(const std::string& arg);
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  const std::string& path() const { return path_; }  ///< what the writers write
  bool toStdout() const { return !tmp_.empty(); }
  /// Standard output: copies the written file there. A file: nothing to do.
  void commit();

private:
  std::string path_, tmp_;
};

}  // namespace rangenav::cli
