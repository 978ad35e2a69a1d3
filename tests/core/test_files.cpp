// core/Paths, core/AtomicFile and core/Interrupt: the stem rule, output directories a failed
// command removes again, errors that name their cause (ENOSPC from /dev/full, EACCES/EPERM from
// /sys), our temporaries recognised exactly and removed only when their process is gone, stop
// requests.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Interrupt.hpp"
#include "core/Paths.hpp"

namespace rangenav {
namespace {

std::string freshDir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "rangenav_core_" + name + "_" + std::to_string(::getpid());
  EXPECT_EQ(std::system(("rm -rf '" + d + "' && mkdir -p '" + d + "'").c_str()), 0);
  return d;
}

bool exists(const std::string& p) {
  struct stat st {};
  return ::lstat(p.c_str(), &st) == 0;
}

void touch(const std::string& p, const std::string& text = "x") { std::ofstream(p, std::ios::binary) << text; }

/// A process id that no longer exists (a child that has exited and been reaped).
pid_t deadPid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);
  return child;
}

/// What the operating system says when `path` is opened for writing (independently of our code).
std::string openCause(const std::string& path) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd >= 0) {
    ::close(fd);
    ::unlink(path.c_str());
    return "";
  }
  return std::strerror(errno);
}

TEST(Paths, StemWithoutExtensionAndDirectory) {
  EXPECT_EQ(stemOf("dir/a.b.pgm"), "a.b");
  EXPECT_EQ(stemOf("scan04.range"), "scan04");
  EXPECT_EQ(stemOf("dir.d/scan"), "scan");
  EXPECT_EQ(stemOf("/abs/.hidden"), ".hidden");
  EXPECT_EQ(stemOf("dir/"), "");
  EXPECT_EQ(withoutExtension("dir/a.b.pgm"), "dir/a.b");
  EXPECT_EQ(withoutExtension("dir.d/scan"), "dir.d/scan");
  EXPECT_EQ(withoutExtension("dir/.hidden"), "dir/.hidden");
  EXPECT_EQ(withoutExtension("x.range"), "x");
  EXPECT_EQ(directoryOf("dir/sub/a.pcd"), "dir/sub");
  EXPECT_EQ(directoryOf("a.pcd"), ".");
  EXPECT_EQ(directoryOf("/a.pcd"), "/");
}

TEST(Paths, CreatedDirectoriesAreRemovedAgainUnlessKeptOrNotEmpty) {
  const std::string d = freshDir("dirs");
  {
    CreatedDirectories c(d + "/a/b/c");
    EXPECT_TRUE(exists(d + "/a/b/c"));
    EXPECT_EQ(c.created(), (std::vector<std::string>{d + "/a", d + "/a/b", d + "/a/b/c"}));
  }
  EXPECT_FALSE(exists(d + "/a"));  // every level it made, innermost first
  {
    CreatedDirectories c(d + "/k/l");
    c.keep();
  }
  EXPECT_TRUE(exists(d + "/k/l"));
  {
    CreatedDirectories c(d + "/k/l/m/n");  // k/l existed: only m and m/n are its own
    touch(d + "/k/l/m/user.txt");
    // A stale temporary of ours does not keep a directory alive; the user's file does.
    touch(d + "/k/l/m/n/.x.pcd.tmp." + std::to_string(deadPid()) + ".3.pcd");
  }
  EXPECT_FALSE(exists(d + "/k/l/m/n"));
  EXPECT_TRUE(exists(d + "/k/l/m/user.txt"));
  // Errors name the cause: a file in the way, a place the OS refuses.
  touch(d + "/file");
  try {
    CreatedDirectories c(d + "/file/sub");
    ADD_FAILURE() << "expected an IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(d + "/file/sub"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("Not a directory"), std::string::npos) << e.what();
  }
  const int rc = ::mkdir("/sys/rangenav_test_dir", 0777);
  if (rc == 0) {
    ::rmdir("/sys/rangenav_test_dir");
    GTEST_SKIP() << "/sys is writable here";
  }
  const std::string why = std::strerror(errno);
  try {
    CreatedDirectories c("/sys/rangenav_test_dir");
    ADD_FAILURE() << "expected an IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
  }
}

TEST(AtomicFile, WriteErrorsNameTheirCause) {
  // /dev/full accepts the open and fails every write with ENOSPC.
  try {
    writeFileBytes("/dev/full", std::string(100000, 'x'));
    ADD_FAILURE() << "expected an IoError";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()), "/dev/full: write failed (No space left on device)");
  }
  // A file the OS will not let us create (tests run as root: permissions do not stop root, /sys does).
  const std::string target = "/sys/rangenav_test_file.json";
  const std::string why = openCause(target + ".probe");
  if (why.empty()) GTEST_SKIP() << "/sys accepts new files here";
  try {
    writeFileAtomically(target, "{}\n");
    ADD_FAILURE() << "expected an IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(target + ": cannot open for writing (" + why + ")"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(exists(target));
}

TEST(AtomicFile, ReadErrorsNameTheirCause) {
  const std::string d = freshDir("read");
  try {
    readFile(d + "/missing.json");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), d + "/missing.json: no such file");
  }
  EXPECT_THROW(readFile(d), InputError);  // a directory
}

TEST(AtomicFile, RecognisesExactlyOurTemporaryNames) {
  long pid = 0;
  EXPECT_TRUE(parseTemporaryName(".scan04.pcd.tmp.2767.5.pcd", pid));  // StagedOutputs
  EXPECT_EQ(pid, 2767);
  EXPECT_TRUE(parseTemporaryName("scan04.batch.json.tmp.31.0", pid));   // writeAtomically
  EXPECT_EQ(pid, 31);
  EXPECT_TRUE(parseTemporaryName(".scan.tmp.8.1", pid));                // staged, no extension
  EXPECT_TRUE(parseTemporaryName(".a.pcd.tmp.9.1.pcd.tmp.9.4", pid));   // written atomically onto a staged path
  EXPECT_EQ(pid, 9);
  for (const char* other : {"scan.pcd", "notes.tmp.txt", "a.tmp.12x.3", "a.tmp.12.", "a.tmp..3", ".tmp.1.2", "x.tmp.1",
                            "a.pcd.tmp.1.2.pcd", "dir/a.tmp.1.2"})
    EXPECT_FALSE(parseTemporaryName(other, pid)) << other;
  // The staged form must keep its own extension.
  EXPECT_FALSE(parseTemporaryName(".a.pcd.tmp.1.2.ply", pid));
}

TEST(AtomicFile, RemovesStaleTemporariesOfDeadProcessesOnly) {
  const std::string d = freshDir("stale");
  const std::string dead = std::to_string(deadPid()), self = std::to_string(::getpid());
  const std::vector<std::string> stale = {".scan04.pcd.tmp." + dead + ".5.pcd", "scan04.batch.json.tmp." + dead + ".0"};
  const std::vector<std::string> kept = {".scan05.pcd.tmp." + self + ".1.pcd",  // a live process's (this one)
                                         ".scan06.pcd.tmp.1.1.pcd",             // pid 1 is alive
                                         "notes.tmp." + dead + ".txt",          // not our form
                                         "scan04.pcd", "scan04.tmp"};
  for (const auto& f : stale) touch(d + "/" + f);
  for (const auto& f : kept) touch(d + "/" + f);
  EXPECT_EQ(::mkdir((d + "/sub.tmp." + dead + ".7").c_str(), 0777), 0);  // a directory of that name stays
  EXPECT_EQ(removeStaleTemporaries(d), stale.size());
  for (const auto& f : stale) EXPECT_FALSE(exists(d + "/" + f)) << f;
  for (const auto& f : kept) EXPECT_TRUE(exists(d + "/" + f)) << f;
  EXPECT_TRUE(exists(d + "/sub.tmp." + dead + ".7"));
  EXPECT_EQ(removeStaleTemporaries(d + "/missing"), 0u);
}

TEST(AtomicFile, TemporariesLeftAtASignalAreRemovedBeforeExit) {
  const std::string d = freshDir("exit");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // Two staged outputs written, one committed batch already in place; then the "signal".
    StagedOutputs done;
    writeFileBytes(done.stage(d + "/done.json"), "{}");
    done.commit();
    auto* pending = new StagedOutputs;  // never destroyed: the process ends in the middle
    writeFileBytes(pending->stage(d + "/a.pcd"), "a");
    writeFileBytes(pending->stage(d + "/b.json"), "b");
    ::_exit(static_cast<int>(removeTemporariesForExit()));
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);  // the two pending temporaries
  EXPECT_TRUE(exists(d + "/done.json"));
  EXPECT_FALSE(exists(d + "/a.pcd"));
  EXPECT_FALSE(exists(d + "/b.json"));
  EXPECT_EQ(removeStaleTemporaries(d), 0u);  // nothing of the child's left to remove
}

TEST(Interrupt, FirstStopRequestWinsUntilCleared) {
  clearStopRequest();
  EXPECT_EQ(stopRequested(), 0);
  EXPECT_NO_THROW(throwIfStopRequested("here"));
  requestStop(SIGTERM);
  requestStop(SIGINT);
  EXPECT_EQ(stopRequested(), SIGTERM);
  try {
    throwIfStopRequested("before stage 'x'");
    ADD_FAILURE() << "expected Interrupted";
  } catch (const Interrupted& e) {
    EXPECT_EQ(e.signal(), SIGTERM);
    EXPECT_EQ(std::string(e.what()), "interrupted by SIGTERM before stage 'x'");
  }
  clearStopRequest();
  EXPECT_EQ(stopRequested(), 0);
  EXPECT_EQ(signalName(SIGINT), "SIGINT");
  EXPECT_EQ(signalName(64), "signal 64");
}

}  // namespace
}  // namespace rangenav
