#pragma once
/// \file CliTest.hpp
/// Running the built `rangenav` binary from a test, as a user would: exit status, stdout, stderr.
/// Test binaries that use it define RANGENAV_CLI (the binary's path) at compile time.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace rangenav::testsupport {

struct CliRun {
  int status = -1;  ///< exit status, -1 if the process did not exit normally
  std::string out, err;
};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void writeText(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

inline bool exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

/// An empty directory under the test temp dir, unique to this process: <tmp>/rangenav_<name>_<pid>.
/// With create = false the directory is removed but not made again (for outputs a command creates).
inline std::string freshDir(const std::string& name, bool create = true) {
  const std::string d = ::testing::TempDir() + "rangenav_" + name + "_" + std::to_string(::getpid());
  const std::string cmd = "rm -rf '" + d + "'" + (create ? " && mkdir -p '" + d + "'" : std::string());
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return d;
}

/// A path in the source tree.
inline std::string sourcePath(const std::string& rel) { return std::string(RANGENAV_SOURCE_DIR) + "/" + rel; }

#ifdef RANGENAV_CLI
/// Runs `rangenav ARGS` (ARGS as a shell would split them) and captures everything.
inline CliRun runCli(const std::string& args, const std::string& env = "") {
  static int n = 0;
  const std::string base = ::testing::TempDir() + "rangenav_cli_run_" + std::to_string(::getpid()) + "_" + std::to_string(n++);
  const std::string cmd = env + (env.empty() ? "" : " ") + std::string(RANGENAV_CLI) + " " + args + " >" + base + ".out 2>" + base + ".err";
  const int rc = std::system(cmd.c_str());
  CliRun r;
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.out = slurp(base + ".out");
  r.err = slurp(base + ".err");
  std::remove((base + ".out").c_str());
  std::remove((base + ".err").c_str());
  return r;
}
#endif

/// Number of lines (newline characters) in s.
inline int lineCount(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

}  // namespace rangenav::testsupport
