#pragma once
// Reading occupancy maps in the ROS map_server format (docs/navigation.md, "Maps").
//
// FILE.yaml (every key as map_server's; unknown keys are errors with the line):
//   image: maze.pgm           the image, relative to the YAML file; PGM (P5 binary or P2
//                             text, 8 or 16 bit) or PNG (8 or 16 bit, grey or colour, the
//                             channels averaged)
//   resolution: 0.05          cell edge [m], > 0
//   origin: [x, y, yaw]       the pose of the image's lower-left pixel [m, m, rad]
//   occupied_thresh: 0.65     p > this: occupied, in [0, 1]
//   free_thresh: 0.196        p < this: free, in [0, free_thresh <= occupied_thresh]
//   negate: 0                 0 or 1 (or false / true)
//   mode: trinary             the only mode read (scale and raw are refused)
// With v a pixel's value and m the image's maximum (255 for 8 bits),
//   p = (m - v) / m, or v / m with negate: 1 (so black is occupied unless negated);
// other cells are unknown. The image's top row is the grid's last row (y grows upwards).

#include <string>

#include "ugv/navigation/occupancy_grid.h"

namespace ugv {

/// A grey image as read from a file (values in 0 .. max_value).
struct GreyImage {
  int width = 0;
  int height = 0;
  int max_value = 255;
  std::vector<int> pixels;  ///< row-major, top row first
};

/// Reads a PGM (P5 or P2) file; a bad header is an InputError naming the file and its line.
GreyImage ReadPgm(const std::string& path);
/// Reads a PNG file through libpng, colour channels averaged and alpha dropped.
GreyImage ReadPng(const std::string& path);
/// Writes an 8-bit P5 PGM (for generated maps and tests).
void WritePgm(const std::string& path, const GreyImage& image);

struct MapFile {
  std::string yaml_path;
  std::string image_path;
  double occupied_thresh = 0.65;
  double free_thresh = 0.196;
  bool negate = false;
  OccupancyGrid grid;
};

/// Loads FILE.yaml and its image (errors name the file and the line).
MapFile LoadMapFile(const std::string& yaml_path);

}  // namespace ugv
