// Fuzz target: the occupancy-map image readers (ReadPgm: P5/P2 header, comments,
// 8/16-bit pixels; ReadPng through libpng) and, for an image that reads, the map YAML
// reader, inflation and the grid planner on it. The input is the image file.

#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "ugv/navigation/grid_planner.h"
#include "ugv/navigation/map_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string pgm = ugv::fuzz::WriteScratch("map.pgm", data, size);
  ugv::fuzz::Expect("ReadPng",
                    [&] { ugv::ReadPng(ugv::fuzz::WriteScratch("map.png", data, size)); });
  ugv::GreyImage image;
  if (!ugv::fuzz::Expect("ReadPgm", [&] { image = ugv::ReadPgm(pgm); })) return 0;
  if (static_cast<long>(image.width) * image.height > 1 << 16) return 0;  // keep runs short
  static const std::string text = "image: map.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n";
  const std::string yaml = ugv::fuzz::WriteScratch(
      "map.yaml", reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
  ugv::MapFile map;
  if (!ugv::fuzz::Expect("LoadMapFile", [&] { map = ugv::LoadMapFile(yaml); })) return 0;
  const ugv::Costmap costmap = ugv::Inflate(map.grid, {0.16, 0.35, 5.0});
  const double w = map.grid.width * 0.1, h = map.grid.height * 0.1;
  ugv::PlanOnGrid(costmap, {0.05, 0.05}, {w - 0.05, h - 0.05});
  return 0;
}
