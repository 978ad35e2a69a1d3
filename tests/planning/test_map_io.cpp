#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <sys/stat.h>

#include "core/Error.hpp"
#include "mapping/MapIO.hpp"
#include "tests/planning/TestGrids.hpp"

using namespace rangenav;

namespace {

std::string tempDir() {
  static const std::string dir = [] {
    std::string d = ::testing::TempDir() + "/rangenav_mapio_" + std::to_string(::getpid());
    ::mkdir(d.c_str(), 0755);
    return d;
  }();
  return dir;
}

std::string writeText(const std::string& name, const std::string& text) {
  const std::string path = tempDir() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  return path;
}

std::string p5(int w, int h, const std::vector<int>& px, int maxval = 255) {
  std::string s = "P5\n" + std::to_string(w) + " " + std::to_string(h) + "\n" + std::to_string(maxval) + "\n";
  for (int v : px) s += static_cast<char>(v);
  return s;
}

const char* kYaml =
    "image: %s\n"
    "resolution: 0.1\n"
    "origin: [1.0, -2.0, 0.5]\n"
    "negate: %d\n"
    "occupied_thresh: 0.65\n"
    "free_thresh: 0.196\n"
    "%s";

std::string yaml(const std::string& image, int negate = 0, const std::string& extra = "") {
  char buf[512];
  std::snprintf(buf, sizeof buf, kYaml, image.c_str(), negate, extra.c_str());
  return buf;
}

/// Message of the exception `f` throws as E (fails the test if none).
template <typename E, typename F>
std::string messageOf(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an exception";
  return "";
}

}  // namespace

TEST(RosMap, TrinaryImageIsFlippedIntoGridRows) {
  // Top image row: occupied, free, unknown; bottom row: free, occupied, p = 155/255 = 0.61 (unknown).
  writeText("tri.pgm", p5(3, 2, {0, 254, 205, 254, 0, 100}));
  const std::string y = writeText("tri.yaml", yaml("tri.pgm"));
  const RosMap map = readRosMap(y);
  const Grid2D& g = map.grid;
  ASSERT_EQ(g.width, 3);
  ASSERT_EQ(g.height, 2);
  EXPECT_DOUBLE_EQ(g.resolution_m, 0.1);
  EXPECT_DOUBLE_EQ(g.origin_m.x(), 1.0);
  EXPECT_DOUBLE_EQ(g.origin_m.y(), -2.0);
  EXPECT_DOUBLE_EQ(map.meta.origin_yaw_rad, 0.5);
  EXPECT_EQ(map.meta.mode, RosMapMode::Trinary);
  EXPECT_EQ(g.at(0, 1), Cell::Occupied);
  EXPECT_EQ(g.at(1, 1), Cell::Empty);
  EXPECT_EQ(g.at(2, 1), Cell::Unknown);
  EXPECT_EQ(g.at(0, 0), Cell::Empty);
  EXPECT_EQ(g.at(1, 0), Cell::Occupied);
  EXPECT_EQ(g.at(2, 0), Cell::Unknown);
  // World position of the top-left pixel's centre.
  EXPECT_NEAR(g.cellCentre(0, 1).x(), 1.05, 1e-12);
  EXPECT_NEAR(g.cellCentre(0, 1).y(), -1.85, 1e-12);
}

TEST(RosMap, NegateRawScaleAndAsciiPgm) {
  writeText("neg.pgm", p5(2, 1, {0, 254}));
  const Grid2D neg = readRosMap(writeText("neg.yaml", yaml("neg.pgm", 1))).grid;
  EXPECT_EQ(neg.at(0, 0), Cell::Empty);     // p = 0/255
  EXPECT_EQ(neg.at(1, 0), Cell::Occupied);  // p = 254/255

  writeText("raw.pgm", p5(4, 1, {0, 100, 255, 50}));
  const Grid2D raw = readRosMap(writeText("raw.yaml", yaml("raw.pgm", 0, "mode: raw\n"))).grid;
  EXPECT_EQ(raw.at(0, 0), Cell::Empty);
  EXPECT_EQ(raw.at(1, 0), Cell::Occupied);
  EXPECT_EQ(raw.at(2, 0), Cell::Unknown);
  EXPECT_EQ(raw.at(3, 0), Cell::Unknown);  // 0.5 between the thresholds

  writeText("scale.pgm", p5(3, 1, {0, 254, 128}));
  const Grid2D sc = readRosMap(writeText("scale.yaml", yaml("scale.pgm", 0, "mode: scale\n"))).grid;
  EXPECT_EQ(sc.at(0, 0), Cell::Occupied);
  EXPECT_EQ(sc.at(1, 0), Cell::Empty);
  EXPECT_EQ(sc.at(2, 0), Cell::Unknown);

  // P2 with comments and a maxval of 15: grey 15 is white (free), 0 black (occupied).
  writeText("ascii.pgm", "P2\n# a comment\n3 1 # size\n15\n0 15\n 8\n");
  const Grid2D as = readRosMap(writeText("ascii.yaml", yaml("ascii.pgm"))).grid;
  EXPECT_EQ(as.at(0, 0), Cell::Occupied);
  EXPECT_EQ(as.at(1, 0), Cell::Empty);
  EXPECT_EQ(as.at(2, 0), Cell::Unknown);  // 8/15 -> 136 -> p = 0.47
}

TEST(RosMap, WriteThenReadGivesTheSameGrid) {
  std::mt19937 rng(3);
  Grid2D g = test::randomGrid(rng, 23, 17, 0.3, 0.3, 0, 0.05);
  g.origin_m = Eigen::Vector2d(-3.25, 7.5);
  for (bool ascii : {false, true}) {
    const std::string y = tempDir() + (ascii ? "/rt_ascii.yaml" : "/rt.yaml");
    writeRosMap(y, g, 0.25, "", ascii);
    const RosMap back = readRosMap(y);
    EXPECT_EQ(back.grid.width, g.width);
    EXPECT_EQ(back.grid.height, g.height);
    EXPECT_DOUBLE_EQ(back.grid.resolution_m, g.resolution_m);
    EXPECT_DOUBLE_EQ(back.grid.origin_m.x(), -3.25);
    EXPECT_DOUBLE_EQ(back.grid.origin_m.y(), 7.5);
    EXPECT_DOUBLE_EQ(back.meta.origin_yaw_rad, 0.25);
    EXPECT_TRUE(back.grid.cells == g.cells);
  }
  // The YAML carries the digits that mean something: 0.05, not 0.050000000000000003.
  std::ifstream yin(tempDir() + "/rt.yaml");
  const std::string ytext((std::istreambuf_iterator<char>(yin)), std::istreambuf_iterator<char>());
  EXPECT_NE(ytext.find("\nresolution: 0.05\n"), std::string::npos) << ytext;
  EXPECT_NE(ytext.find("\norigin: [-3.25, 7.5, 0.25]\n"), std::string::npos) << ytext;
  // The image beside it is what map_saver writes: top row first.
  const PgmImage img = readPgm(tempDir() + "/rt.pgm");
  for (int c = 0; c < g.width; ++c) {
    const Cell top = g.at(c, g.height - 1);
    EXPECT_EQ(img.pixels[static_cast<std::size_t>(c)], top == Cell::Occupied ? 0 : (top == Cell::Empty ? 254 : 205));
  }
}

TEST(RosMap, MalformedFilesAreRejectedNamingFileAndLine) {
  writeText("ok.pgm", p5(2, 2, {0, 0, 0, 0}));
  // Missing image: FormatError naming the YAML file and the line of `image`.
  {
    const std::string y = writeText("noimg.yaml", yaml("absent.pgm"));
    const std::string msg = messageOf<FormatError>([&] { readRosMap(y); });
    EXPECT_NE(msg.find("noimg.yaml:1"), std::string::npos) << msg;
    EXPECT_NE(msg.find("absent.pgm"), std::string::npos) << msg;
  }
  // Unknown mode, unknown key, bad numbers: ConfigError with file:line.
  {
    const std::string y = writeText("mode.yaml", yaml("ok.pgm", 0, "mode: fancy\n"));
    const std::string msg = messageOf<ConfigError>([&] { readRosMap(y); });
    EXPECT_NE(msg.find("mode.yaml:7"), std::string::npos) << msg;
    EXPECT_NE(msg.find("trinary"), std::string::npos) << msg;
  }
  {
    const std::string y = writeText("key.yaml", yaml("ok.pgm", 0, "colour: red\n"));
    const std::string msg = messageOf<ConfigError>([&] { readRosMap(y); });
    EXPECT_NE(msg.find("colour"), std::string::npos) << msg;
  }
  EXPECT_THROW(readRosMap(writeText("res.yaml", "image: ok.pgm\nresolution: -1\norigin: [0,0,0]\nnegate: 0\n"
                                                 "occupied_thresh: 0.65\nfree_thresh: 0.196\n")),
               ConfigError);
  EXPECT_THROW(readRosMap(writeText("resnum.yaml", "image: ok.pgm\nresolution: fine\norigin: [0,0,0]\nnegate: 0\n"
                                                    "occupied_thresh: 0.65\nfree_thresh: 0.196\n")),
               ConfigError);
  EXPECT_THROW(readRosMap(writeText("neg2.yaml", yaml("ok.pgm", 2))), ConfigError);
  EXPECT_THROW(readRosMap(writeText("thr.yaml", "image: ok.pgm\nresolution: 0.1\norigin: [0,0,0]\nnegate: 0\n"
                                                 "occupied_thresh: 0.1\nfree_thresh: 0.5\n")),
               ConfigError);
  EXPECT_THROW(readRosMap(writeText("origin.yaml", "image: ok.pgm\nresolution: 0.1\norigin: [0,0]\nnegate: 0\n"
                                                    "occupied_thresh: 0.65\nfree_thresh: 0.196\n")),
               ConfigError);
  // Missing file and a directory.
  EXPECT_THROW(readRosMap(tempDir() + "/nothing.yaml"), ConfigError);
  EXPECT_THROW(readRosMap(tempDir()), ConfigError);
  // A directory as the image.
  ::mkdir((tempDir() + "/dir.pgm").c_str(), 0755);
  EXPECT_THROW(readRosMap(writeText("dirimg.yaml", yaml("dir.pgm"))), FormatError);
}

TEST(Pgm, MalformedImagesAreRejectedWithLineOrByteOffset) {
  auto msg = [](const std::string& bytes) { return messageOf<FormatError>([&] { parsePgm(bytes, "img.pgm"); }); };
  EXPECT_NE(msg("P6\n1 1\n255\nx").find("img.pgm:1"), std::string::npos);
  EXPECT_NE(msg("P5\n2 x\n255\n").find("img.pgm:2"), std::string::npos);
  EXPECT_NE(msg("P5\n2 2\n65535\n").find("1..255"), std::string::npos);
  const std::string trunc = msg(p5(4, 4, {1, 2, 3}).substr(0, 16));
  EXPECT_NE(trunc.find("byte offset"), std::string::npos) << trunc;
  EXPECT_NE(msg("P2\n2 2\n255\n1 2\n3 zz\n").find("img.pgm:5"), std::string::npos);
  EXPECT_NE(msg("P2\n2 1\n15\n1 16\n").find("exceeds maxval"), std::string::npos);
  EXPECT_NE(msg("P2\n1 1\n255\n1 2\n").find("unexpected data"), std::string::npos);
  EXPECT_NE(msg("P5\n0 3\n255\n").find("positive"), std::string::npos);
  EXPECT_THROW(readPgm(tempDir() + "/none.pgm"), FormatError);
  // A well-formed one parses exactly.
  const PgmImage img = parsePgm("P2 2 2 255 1 2 3 4", "inline");
  EXPECT_EQ(img.pixels, (std::vector<std::uint8_t>{1, 2, 3, 4}));
  EXPECT_EQ(parsePgm(encodePgm(img), "again").pixels, img.pixels);
  EXPECT_EQ(parsePgm(encodePgm(img, true), "again").pixels, img.pixels);
}

TEST(MovingAi, ReadsRowsTopDownAndConvertsCellIndices) {
  const std::string text = "type octile\nheight 3\nwidth 4\nmap\n.@G.\nS.T.\n..W@\n";
  const Grid2D g = parseMovingAiMap(text, "m.map", 0.5);
  ASSERT_EQ(g.width, 4);
  ASSERT_EQ(g.height, 3);
  EXPECT_DOUBLE_EQ(g.resolution_m, 0.5);
  const char* expect[3] = {"..##", "..#.", ".#.."};  // grid rows 0 (bottom) .. 2 (top)
  for (int row = 0; row < 3; ++row)
    for (int x = 0; x < 4; ++x)
      EXPECT_EQ(g.at(x, row), expect[row][x] == '#' ? Cell::Occupied : Cell::Empty) << x << "," << row;
  // MovingAI (x = 1, y = 0) is the '@' of the first line.
  const Eigen::Vector2i c = movingAiToGrid(1, 0, g.height);
  EXPECT_EQ(c, Eigen::Vector2i(1, 2));
  EXPECT_EQ(g.at(c.x(), c.y()), Cell::Occupied);
  EXPECT_EQ(gridToMovingAi(c.x(), c.y(), g.height), Eigen::Vector2i(1, 0));
  // CRLF line endings are accepted.
  std::string crlf;
  for (char ch : text) crlf += ch == '\n' ? std::string("\r\n") : std::string(1, ch);
  EXPECT_TRUE(parseMovingAiMap(crlf, "crlf.map", 0.5).cells == g.cells);
  // Round trip through a file.
  const std::string path = tempDir() + "/rt.map";
  writeMovingAiMap(path, g);
  EXPECT_TRUE(readMovingAiMap(path, 0.5).cells == g.cells);
}

TEST(MovingAi, MalformedFilesAreRejectedNamingFileAndLine) {
  auto msg = [](const std::string& text) {
    return messageOf<FormatError>([&] { parseMovingAiMap(text, "bad.map", 1.0); });
  };
  EXPECT_NE(msg("kind octile\nheight 1\nwidth 1\nmap\n.\n").find("bad.map:1"), std::string::npos);
  EXPECT_NE(msg("type octile\nheight x\nwidth 1\nmap\n.\n").find("bad.map:2"), std::string::npos);
  EXPECT_NE(msg("type octile\nheight 1\nwidth -3\nmap\n.\n").find("bad.map:3"), std::string::npos);
  EXPECT_NE(msg("type octile\nheight 1\nwidth 1\nmaps\n.\n").find("bad.map:4"), std::string::npos);
  const std::string row = msg("type octile\nheight 2\nwidth 3\nmap\n...\n..\n");
  EXPECT_NE(row.find("bad.map:6"), std::string::npos) << row;
  EXPECT_NE(row.find("expected 3"), std::string::npos) << row;
  EXPECT_NE(msg("type octile\nheight 3\nwidth 1\nmap\n.\n.\n").find("bad.map:7"), std::string::npos);
  EXPECT_NE(msg("type octile\nheight 1\nwidth 1\nmap\n.\n.\n").find("bad.map:6"), std::string::npos);
  EXPECT_THROW(readMovingAiMap(tempDir() + "/missing.map", 1.0), FormatError);
  EXPECT_THROW(readMovingAiMap(tempDir(), 1.0), FormatError);
  EXPECT_THROW(parseMovingAiMap("type octile\nheight 1\nwidth 1\nmap\n.\n", "x", 0.0), InputError);
}
