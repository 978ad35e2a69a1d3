#pragma once
// Helpers shared by the io tests: temporary files, raw bytes and error checks.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <dirent.h>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "core/RangeImage.hpp"

namespace rangenav::test {

/// A fresh directory under ::testing::TempDir() for one test.
inline std::string testDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string dir = ::testing::TempDir();
  if (!dir.empty() && dir.back() != '/') dir += '/';
  dir += std::string("rangenav_io_") + info->test_suite_name() + "_" + info->name();
  for (auto& c : dir)
    if (c == '*' || c == '?') c = '_';
  ::mkdir(dir.c_str(), 0755);
  // Start empty: files left by an earlier run must not satisfy or break this one.
  if (DIR* d = ::opendir(dir.c_str())) {
    while (dirent* e = ::readdir(d))
      if (std::strcmp(e->d_name, ".") != 0 && std::strcmp(e->d_name, "..") != 0)
        std::remove((dir + "/" + e->d_name).c_str());
    ::closedir(d);
  }
  return dir;
}

inline void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

inline std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline bool exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

/// Names of the entries of `dir` that contain `part`.
inline std::vector<std::string> entriesContaining(const std::string& dir, const std::string& part) {
  std::vector<std::string> out;
  if (DIR* d = ::opendir(dir.c_str())) {
    while (dirent* e = ::readdir(d))
      if (std::strstr(e->d_name, part.c_str())) out.emplace_back(e->d_name);
    ::closedir(d);
  }
  return out;
}

/// Runs f, expects exactly an exception of type E (or a subclass) whose message contains every
/// string of `parts`.
template <class E>
void expectError(const std::function<void()>& f, const std::vector<std::string>& parts) {
  try {
    f();
  } catch (const E& e) {
    const std::string what = e.what();
    for (const auto& p : parts) EXPECT_NE(what.find(p), std::string::npos) << "message '" << what << "' lacks '" << p << "'";
    return;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type, message: " << e.what();
    return;
  }
  ADD_FAILURE() << "no exception thrown";
}

/// Bitwise equality of two double buffers (NaN payloads included).
inline bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

inline void expectSameImage(const RangeImage& a, const RangeImage& b) {
  EXPECT_EQ(a.rows, b.rows);
  EXPECT_EQ(a.cols, b.cols);
  EXPECT_TRUE(sameBits(a.range, b.range)) << "range buffers differ";
  EXPECT_EQ(a.valid, b.valid) << "validity differs";
  EXPECT_TRUE(sameBits(a.intensity, b.intensity)) << "intensity buffers differ";
}

}  // namespace rangenav::test
