// Regression tests for issue 12 (hardening) in io/: sizes a header claims are checked against
// the documented pixel limit (docs/limits.md) before anything is read or allocated, and whole
// files are read with 64-bit counts. The inputs are made here.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <string>

#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Limits.hpp"
#include "core/RangeImage.hpp"
#include "io/CloudIO.hpp"
#include "io/RangeIO.hpp"
#include "tests/io/IoTestUtil.hpp"

namespace rangenav {
namespace {

using test::testDir;
using test::writeBytes;

std::string usfHeader(long long rows, long long cols) {
  std::string h = "rows: " + std::to_string(rows) + "\ncols: " + std::to_string(cols) + "\n";
  for (int i = 0; i < 8; ++i) h += "x\n";
  return h + "\n";
}

/// The message of the InputError `f` throws ("" if it throws none).
template <typename F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(IoLimits, CheckImagePixelsIsExactAndCannotOverflow) {
  EXPECT_NO_THROW(checkImagePixels(8192, 8192, "x"));
  EXPECT_NO_THROW(checkImagePixels(1, kMaxImagePixels, "x"));
  EXPECT_THROW(checkImagePixels(8192, 8193, "x"), FormatError);
  EXPECT_THROW(checkImagePixels(1LL << 40, 1LL << 40, "x"), FormatError);
  const std::string m = errorOf([] { checkImagePixels(65536, 65536, "f.range:1-2: USF rows x cols"); });
  EXPECT_NE(m.find("f.range:1-2: USF rows x cols: 65536 x 65536 = 4294967296 pixels"), std::string::npos) << m;
  EXPECT_NE(m.find(std::to_string(kMaxImagePixels)), std::string::npos) << m;
  EXPECT_THROW(RangeImage(65536, 65536), FormatError);  // the constructor checks too
}

TEST(IoLimits, CompleteSparseUsfBeyondThePixelLimitIsRefusedFromItsHeader) {
  // Was: a complete 65536 x 65536 USF file (17 GiB, sparse) made `info` read 2 GiB, then report
  // "truncated ... found 2147483413" (a 32-bit read count). Now the header alone decides.
  const std::string path = testDir() + "/huge.range";
  const std::string header = usfHeader(65536, 65536);
  writeBytes(path, header);
  const off_t total = static_cast<off_t>(header.size()) + (off_t{65536} * 65536 * 4);
  const int fd = ::open(path.c_str(), O_WRONLY);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::ftruncate(fd, total), 0) << "file system without sparse files?";
  ::close(fd);
  EXPECT_EQ(fileSize(path), static_cast<std::uint64_t>(total));
  const auto t0 = std::chrono::steady_clock::now();
  for (auto read : {std::function<void()>([&] { readUsf(path); }), std::function<void()>([&] { readRangeImage(path); }),
                    std::function<void()>([&] { describeFile(path); })}) {
    const std::string m = errorOf(read);
    EXPECT_NE(m.find(path + ":1-2: USF rows x cols: 65536 x 65536 = 4294967296 pixels, more than the limit"),
              std::string::npos)
        << m;
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);  // read no data
  std::remove(path.c_str());
}

TEST(IoLimits, UsfWithinThePixelLimitButTruncatedSaysHowMuchItFound) {
  // 8192 x 8192 is at the limit: the size check against the file follows, with 64-bit counts.
  const std::string path = testDir() + "/short.range";
  writeBytes(path, usfHeader(8192, 8192) + std::string(1000, '\0'));
  const std::string m = errorOf([&] { readUsf(path); });
  EXPECT_NE(m.find("truncated USF data: expected 268435456 bytes"), std::string::npos) << m;
  EXPECT_NE(m.find("found 1000"), std::string::npos) << m;
}

TEST(IoLimits, FileSizeAndPrefixReadTheHeaderOnly) {
  // readFile itself now reads in 64-bit chunks sized from the file (it used to stop near 2^31
  // bytes); a test over 2 GiB costs minutes on a loaded machine, so here the pieces USF uses.
  const std::string path = testDir() + "/small.bin";
  writeBytes(path, "0123456789");
  EXPECT_EQ(fileSize(path), 10u);
  EXPECT_EQ(readFilePrefix(path, 4), "0123");
  EXPECT_EQ(readFilePrefix(path, 100), "0123456789");
  EXPECT_EQ(readFile(path), "0123456789");
  EXPECT_THROW(fileSize(testDir()), InputError);  // a directory
}

TEST(IoLimits, PgmAndPcdHeadersBeyondThePixelLimitNameTheirKeys) {
  const std::string d = testDir();
  // PGM: 65536 x 65536 8-bit samples claimed, 10 bytes given.
  writeBytes(d + "/big.pgm", "P5\n65536 65536\n255\n" + std::string(10, '\0'));
  std::string m = errorOf([&] { readPgm(d + "/big.pgm"); });
  EXPECT_NE(m.find("PGM height x width: 65536 x 65536"), std::string::npos) << m;
  // PCD: 65536 x 65536 one-byte range samples, compressed (the LZF ratio check alone allows a
  // 32 MB file to claim 4 GiB).
  const std::string pcd = "# .PCD v0.7\nVERSION 0.7\nFIELDS range\nSIZE 1\nTYPE U\nCOUNT 1\nWIDTH 65536\nHEIGHT 65536\n"
                          "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4294967296\nDATA binary_compressed\n" + std::string(16, '\0');
  writeBytes(d + "/big.pcd", pcd);
  m = errorOf([&] { readRangePcd(d + "/big.pcd"); });
  EXPECT_NE(m.find("PCD HEIGHT x WIDTH: 65536 x 65536"), std::string::npos) << m;
}

}  // namespace
}  // namespace rangenav
