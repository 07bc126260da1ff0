// The map_server reader (navigation/map_file.h) against hand-made PGM/PNG + YAML files:
// the origin, negate, the thresholds, the row order, and bad files refused with the line.

#include "ugv/navigation/map_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <png.h>

#include <fstream>

#include "test_temp.h"
#include "ugv/core/error.h"

namespace ugv {
namespace {

using ::testing::HasSubstr;

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// A 3 x 2 image, top row first: black, mid grey (128), white / white, 205 (unknown), black.
GreyImage Sample() { return {3, 2, 255, {0, 128, 255, 255, 205, 0}}; }

std::string Yaml(const std::string& image, const std::string& extra = "") {
  return "image: " + image +
         "\nresolution: 0.5\norigin: [1.0, -2.0, 0.0]\noccupied_thresh: 0.65\nfree_thresh: "
         "0.196\n" +
         extra;
}

MapFile LoadWith(const std::string& name, const std::string& yaml) {
  const std::string dir = test::TempDirOfThisProcess();
  WritePgm(dir + "/" + name + ".pgm", Sample());
  WriteText(dir + "/" + name + ".yaml", yaml);
  return LoadMapFile(dir + "/" + name + ".yaml");
}

TEST(MapFile, ThresholdsGiveTheThreeStatesAndTheTopRowIsTheLast) {
  const MapFile f = LoadWith("plain", Yaml("plain.pgm", "negate: 0\n"));
  const OccupancyGrid& g = f.grid;
  ASSERT_EQ(g.width, 3);
  ASSERT_EQ(g.height, 2);
  // Image top row (y = 1): black -> occupied (p = 1), 128 -> p = 0.498 unknown, white free.
  EXPECT_EQ(g.At({0, 1}), CellState::kOccupied);
  EXPECT_EQ(g.At({1, 1}), CellState::kUnknown);
  EXPECT_EQ(g.At({2, 1}), CellState::kFree);
  // Bottom row (y = 0): white free, 205 -> p = 0.196 (just above free_thresh) unknown, black.
  EXPECT_EQ(g.At({0, 0}), CellState::kFree);
  EXPECT_EQ(g.At({1, 0}), CellState::kUnknown);
  EXPECT_EQ(g.At({2, 0}), CellState::kOccupied);
}

TEST(MapFile, NegateSwapsFreeAndOccupied) {
  const MapFile f = LoadWith("negated", Yaml("negated.pgm", "negate: 1\n"));
  EXPECT_EQ(f.grid.At({0, 1}), CellState::kFree);      // black: p = 0
  EXPECT_EQ(f.grid.At({2, 1}), CellState::kOccupied);  // white: p = 1
}

TEST(MapFile, ThresholdsDecideTheGreyCells) {
  // p(128) = 0.498: occupied above 0.4, free below 0.6.
  EXPECT_EQ(LoadWith("low",
                     "image: low.pgm\nresolution: 1\norigin: [0, 0, 0]\n"
                     "occupied_thresh: 0.4\nfree_thresh: 0.1\n")
                .grid.At({1, 1}),
            CellState::kOccupied);
  EXPECT_EQ(LoadWith("high",
                     "image: high.pgm\nresolution: 1\norigin: [0, 0, 0]\n"
                     "occupied_thresh: 0.9\nfree_thresh: 0.6\n")
                .grid.At({1, 1}),
            CellState::kFree);
}

TEST(MapFile, OriginAndResolutionPlaceTheCells) {
  const MapFile f = LoadWith("origin", Yaml("origin.pgm"));
  const Vec2 c = f.grid.CentreOf({0, 0});
  EXPECT_NEAR(c.x, 1.25, 1e-12);
  EXPECT_NEAR(c.y, -1.75, 1e-12);
  EXPECT_EQ(f.grid.CellOf({2.4, -1.1}), (GridIndex{2, 1}));
  // A turned origin turns the grid about its lower-left corner.
  const MapFile turned =
      LoadWith("turned", "image: turned.pgm\nresolution: 1\norigin: [0, 0, 1.5707963267948966]\n");
  const Vec2 t = turned.grid.CentreOf({0, 0});
  EXPECT_NEAR(t.x, -0.5, 1e-12);
  EXPECT_NEAR(t.y, 0.5, 1e-12);
}

TEST(MapFile, TextPgmAndSixteenBitPgmReadAlike) {
  const std::string dir = test::TempDirOfThisProcess();
  WriteText(dir + "/text.pgm", "P2\n# a comment\n3 2\n255\n0 128 255\n255 205 0\n");
  const GreyImage text = ReadPgm(dir + "/text.pgm");
  EXPECT_EQ(text.pixels, Sample().pixels);
  std::string wide = "P5\n1 1\n65535\n";
  wide += static_cast<char>(0x12);
  wide += static_cast<char>(0x34);
  WriteText(dir + "/wide.pgm", wide);
  const GreyImage w = ReadPgm(dir + "/wide.pgm");
  EXPECT_EQ(w.max_value, 65535);
  EXPECT_EQ(w.pixels, std::vector<int>{0x1234});
}

TEST(MapFile, PngReadsLikeThePgm) {
  const std::string dir = test::TempDirOfThisProcess();
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  image.width = 3;
  image.height = 2;
  image.format = PNG_FORMAT_GRAY;
  const std::vector<unsigned char> px = {0, 128, 255, 255, 205, 0};
  ASSERT_TRUE(
      png_image_write_to_file(&image, (dir + "/map.png").c_str(), 0, px.data(), 0, nullptr));
  WriteText(dir + "/png.yaml", Yaml("map.png"));
  const MapFile f = LoadMapFile(dir + "/png.yaml");
  EXPECT_EQ(f.grid.cells, LoadWith("same", Yaml("same.pgm")).grid.cells);
}

void ExpectRefused(const std::string& file, const std::string& what) {
  try {
    if (file.ends_with(".pgm"))
      ReadPgm(file);
    else
      LoadMapFile(file);
    ADD_FAILURE() << "accepted " << file;
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(what)) << e.what();
  }
}

TEST(MapFile, BadPgmHeadersAreRefusedWithTheLine) {
  const std::string dir = test::TempDirOfThisProcess();
  WriteText(dir + "/magic.pgm", "P6\n3 2\n255\n");
  ExpectRefused(dir + "/magic.pgm", "magic.pgm:1: bad PGM header: magic 'P6'");
  WriteText(dir + "/width.pgm", "P5\n# comment\nthree 2\n255\n");
  ExpectRefused(dir + "/width.pgm", "width.pgm:3: bad PGM header: width 'three'");
  WriteText(dir + "/max.pgm", "P5\n3 2\n\n70000\n");
  ExpectRefused(dir + "/max.pgm", "max.pgm:4: bad PGM header: maximum value '70000'");
  WriteText(dir + "/short.pgm", "P5\n3 2\n255\nab");
  ExpectRefused(dir + "/short.pgm", "short.pgm: truncated");
}

TEST(MapFile, BadYamlIsRefusedWithTheLine) {
  const std::string dir = test::TempDirOfThisProcess();
  WritePgm(dir + "/ok.pgm", Sample());
  WriteText(dir + "/res.yaml", "image: ok.pgm\nresolution: -1\norigin: [0, 0, 0]\n");
  ExpectRefused(dir + "/res.yaml", "res.yaml (line 2): resolution = -1 must be > 0");
  WriteText(dir + "/orig.yaml", "image: ok.pgm\nresolution: 1\norigin: [0, 0]\n");
  ExpectRefused(dir + "/orig.yaml", "(line 3): origin must be [x, y, yaw]");
  WriteText(dir + "/neg.yaml", "image: ok.pgm\nresolution: 1\norigin: [0, 0, 0]\nnegate: 2\n");
  ExpectRefused(dir + "/neg.yaml", "(line 4): negate = '2' must be 0 or 1");
  WriteText(dir + "/thr.yaml",
            "image: ok.pgm\nresolution: 1\norigin: [0, 0, 0]\nfree_thresh: 0.9\n");
  ExpectRefused(dir + "/thr.yaml", "(line 4): free_thresh = 0.9 is above occupied_thresh");
  WriteText(dir + "/mode.yaml", "image: ok.pgm\nresolution: 1\norigin: [0, 0, 0]\nmode: raw\n");
  ExpectRefused(dir + "/mode.yaml", "(line 4): mode 'raw' is not supported");
  WriteText(dir + "/key.yaml", "image: ok.pgm\nresolution: 1\norigin: [0, 0, 0]\ncolour: 1\n");
  ExpectRefused(dir + "/key.yaml", "(line 4): unknown key 'colour'");
  WriteText(dir + "/img.yaml", "image: none.pgm\nresolution: 1\norigin: [0, 0, 0]\n");
  ExpectRefused(dir + "/img.yaml", "(line 1): image");
}

}  // namespace
}  // namespace ugv
