#include "apps/CliFiles.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>

#include "core/Error.hpp"

namespace rangenav::cli {
namespace {

/// A new empty file in $TMPDIR (or /tmp); its path.
std::string makeTemporary() {
  const char* dir = std::getenv("TMPDIR");
  std::string t = std::string(dir && *dir ? dir : "/tmp") + "/rangenav-XXXXXX";
  const int fd = ::mkstemp(&t[0]);
  if (fd < 0) throw IoError(t + ": cannot create a temporary file");
  ::close(fd);
  return t;
}

/// Copies everything from `in` to the file `path`.
void copyStream(std::istream& in, const std::string& path, const std::string& name) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << in.rdbuf();
  out.flush();
  if (!out) throw IoError(name + ": cannot copy the input to the temporary file " + path);
}

std::string replaceAll(std::string s, const std::string& from, const std::string& to) {
  if (from.empty()) return s;
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
  return s;
}

}  // namespace

InputFile::InputFile(const std::string& arg) : name_(arg == "-" ? "<stdin>" : arg), path_(arg) {
  struct stat st {};
  const bool stream = arg == "-" || (::stat(arg.c_str(), &st) == 0 && (S_ISFIFO(st.st_mode) || S_ISCHR(st.st_mode)));
  if (!stream) return;
  tmp_ = makeTemporary();
  path_ = tmp_;
  try {
    if (arg == "-") {
      copyStream(std::cin, tmp_, name_);
    } else {
      std::ifstream in(arg, std::ios::binary);
      if (!in) throw InputError(arg + ": cannot open for reading");
      copyStream(in, tmp_, name_);
    }
  } catch (...) {
    std::remove(tmp_.c_str());
    throw;
  }
}

InputFile::~InputFile() {
  if (!tmp_.empty()) std::remove(tmp_.c_str());
}

void InputFile::rethrowNamed() const {
  if (tmp_.empty()) throw;
  try {
    throw;
  } catch (const FormatError& e) {
    throw FormatError(replaceAll(e.what(), tmp_, name_));
  } catch (const ConfigError& e) {
    throw ConfigError(replaceAll(e.what(), tmp_, name_));
  } catch (const DegenerateError& e) {
    throw DegenerateError(replaceAll(e.what(), tmp_, name_));
  } catch (const InputError& e) {
    throw InputError(replaceAll(e.what(), tmp_, name_));
  } catch (const IoError& e) {
    throw IoError(replaceAll(e.what(), tmp_, name_));
  } catch (const Error& e) {
    throw Error(replaceAll(e.what(), tmp_, name_));
  }
}

OutputFile::OutputFile(const std::string& arg) : path_(arg) {
  if (arg != "-") return;
  tmp_ = makeTemporary();
  path_ = tmp_;
}

OutputFile::~OutputFile() {
  if (!tmp_.empty()) std::remove(tmp_.c_str());
}

void OutputFile::commit() {
  if (tmp_.empty()) return;
  std::ifstream in(tmp_, std::ios::binary);
  if (!in) throw IoError(tmp_ + ": cannot read back the output for standard output");
  if (in.peek() != std::ifstream::traits_type::eof()) std::cout << in.rdbuf();
  std::cout.flush();
  if (!std::cout) throw IoError("standard output: write failed");
}

}  // namespace rangenav::cli
