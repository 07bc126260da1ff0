#include "ugv/navigation/map_file.h"

#include <fmt/format.h>
#include <png.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include "ugv/core/error.h"
#include "ugv/core/files.h"
#include "ugv/core/yaml_io.h"

namespace ugv {
namespace {

constexpr int kMaxMapCells = 1 << 26;  // 64 Mi cells (8192 x 8192)

// The header tokens of a PGM file, each with its line, skipping '#' comments.
class PgmHeader {
 public:
  PgmHeader(const std::string& path, const std::string& bytes) : path_(path), bytes_(bytes) {}
  std::string Token() {
    for (;;) {
      while (pos_ < bytes_.size() && std::isspace(static_cast<unsigned char>(bytes_[pos_]))) {
        if (bytes_[pos_] == '\n') ++line_;
        ++pos_;
      }
      if (pos_ < bytes_.size() && bytes_[pos_] == '#') {
        while (pos_ < bytes_.size() && bytes_[pos_] != '\n') ++pos_;
        continue;
      }
      break;
    }
    token_line_ = line_;
    std::string t;
    while (pos_ < bytes_.size() && !std::isspace(static_cast<unsigned char>(bytes_[pos_])))
      t += bytes_[pos_++];
    return t;
  }
  int Number(const char* what, int lo, int hi) { return Parse(Token(), what, lo, hi); }
  int Parse(const std::string& t, const char* what, int lo, int hi) const {
    int v = 0;
    std::size_t used = 0;
    try {
      v = std::stoi(t, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (t.empty() || used != t.size() || v < lo || v > hi)
      Fail(fmt::format("{} '{}' is not an integer in {} .. {}", what, t, lo, hi));
    return v;
  }
  [[noreturn]] void Fail(const std::string& what) const {
    throw InputError(fmt::format("{}:{}: bad PGM header: {}", path_, token_line_, what));
  }
  std::size_t pos() const { return pos_; }
  int line() const { return token_line_; }

 private:
  const std::string& path_;
  const std::string& bytes_;
  std::size_t pos_ = 0;
  int line_ = 1;
  int token_line_ = 1;
};

constexpr unsigned long long kMaxImageBytes = 256ull << 20;  // 2^26 16-bit pixels and a header

std::string ReadAll(const std::string& path) {
  std::optional<std::string> bytes = ReadInputFile(path, kMaxImageBytes, "a map image");
  if (!bytes) throw InputError(fmt::format("{}: cannot open file", path));
  return std::move(*bytes);
}

void ReadPgmPixels(PgmHeader& h, const std::string& path, const std::string& bytes, bool binary,
                   GreyImage& img) {
  const std::size_t n = static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height);
  img.pixels.resize(n);
  if (!binary) {
    for (std::size_t i = 0; i < n; ++i) {
      const std::string t = h.Token();
      if (t.empty()) throw InputError(fmt::format("{}: truncated: {} of {} pixels", path, i, n));
      img.pixels[i] = h.Parse(t, "pixel", 0, img.max_value);
    }
    return;
  }
  const std::size_t bpp = img.max_value > 255 ? 2 : 1;
  const std::size_t start = h.pos() + 1;  // one whitespace byte after the maximum value
  if (start > bytes.size() || bytes.size() - start < n * bpp)
    throw InputError(fmt::format("{}: truncated: {} bytes of pixels, {} expected", path,
                                 bytes.size() < start ? 0 : bytes.size() - start, n * bpp));
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data() + start);
  for (std::size_t i = 0; i < n; ++i) {
    const int v = bpp == 2 ? (p[2 * i] << 8) | p[2 * i + 1] : p[i];
    if (v > img.max_value)
      throw InputError(
          fmt::format("{}: pixel {} = {} exceeds the maximum value {}", path, i, v, img.max_value));
    img.pixels[i] = v;
  }
}

}  // namespace

GreyImage ReadPgm(const std::string& path) {
  const std::string bytes = ReadAll(path);
  PgmHeader h(path, bytes);
  const std::string magic = h.Token();
  if (magic != "P5" && magic != "P2")
    h.Fail(fmt::format("magic '{}' is not P5 (binary) or P2 (text)", magic.substr(0, 8)));
  GreyImage img;
  img.width = h.Number("width", 1, kMaxMapCells);
  img.height = h.Number("height", 1, kMaxMapCells);
  if (static_cast<double>(img.width) * img.height > kMaxMapCells)
    h.Fail(fmt::format("{} x {} pixels: at most {} are supported", img.width, img.height,
                       kMaxMapCells));
  img.max_value = h.Number("maximum value", 1, 65535);
  ReadPgmPixels(h, path, bytes, magic == "P5", img);
  return img;
}

GreyImage ReadPng(const std::string& path) {
  CheckInputFile(path, kMaxImageBytes, "a map image");
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str()))
    throw InputError(fmt::format("{}: not a readable PNG file ({})", path, image.message));
  const std::unique_ptr<png_image, void (*)(png_imagep)> guard(&image, png_image_free);
  if (static_cast<double>(image.width) * image.height > kMaxMapCells)
    throw InputError(fmt::format("{}: {} x {} pixels: at most {} are supported", path, image.width,
                                 image.height, kMaxMapCells));
  image.format = PNG_FORMAT_RGB;  // 8 bits per channel, alpha composited away by libpng
  std::vector<unsigned char> rgb(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, rgb.data(), 0, nullptr))
    throw InputError(fmt::format("{}: cannot decode the PNG ({})", path, image.message));
  GreyImage img;
  img.width = static_cast<int>(image.width);
  img.height = static_cast<int>(image.height);
  img.max_value = 255;
  img.pixels.resize(rgb.size() / 3);
  for (std::size_t i = 0; i < img.pixels.size(); ++i)
    img.pixels[i] = (rgb[3 * i] + rgb[3 * i + 1] + rgb[3 * i + 2]) / 3;
  return img;
}

void WritePgm(const std::string& path, const GreyImage& image) {
  std::string bytes = fmt::format("P5\n{} {}\n255\n", image.width, image.height);
  for (int v : image.pixels) bytes += static_cast<char>(std::clamp(v, 0, 255));
  WriteFileAtomically(path, bytes);
}

namespace {

double Threshold(const YamlMap& y, const char* key, double fallback) {
  const double v = y.Number(key, fallback);
  if (v < 0.0 || v > 1.0)
    throw InputError(fmt::format("{} (line {}): {} = {} must be in [0, 1]", y.where(),
                                 y.Raw(key).Mark().line + 1, key, v));
  return v;
}

bool Negate(const YamlMap& y) {
  if (!y.Has("negate")) return false;
  const YAML::Node n = y.Raw("negate");
  const std::string s = n.IsScalar() ? n.Scalar() : std::string();
  if (s == "0" || s == "false") return false;
  if (s == "1" || s == "true") return true;
  throw InputError(
      fmt::format("{} (line {}): negate = '{}' must be 0 or 1", y.where(), n.Mark().line + 1, s));
}

OccupancyGrid GridFromImage(const GreyImage& img, const MapFile& f, double resolution,
                            const Pose2& origin) {
  OccupancyGrid g = MakeGrid(resolution, origin, img.width, img.height, CellState::kUnknown);
  for (int row = 0; row < img.height; ++row)
    for (int x = 0; x < img.width; ++x) {
      const double v = img.pixels[static_cast<std::size_t>(row) * img.width + x];
      const double p = f.negate ? v / img.max_value : (img.max_value - v) / img.max_value;
      CellState s = CellState::kUnknown;
      if (p > f.occupied_thresh)
        s = CellState::kOccupied;
      else if (p < f.free_thresh)
        s = CellState::kFree;
      g.cells[g.Index({x, img.height - 1 - row})] = s;
    }
  return g;
}

}  // namespace

MapFile LoadMapFile(const std::string& yaml_path) {
  const YAML::Node root = LoadYamlFile(yaml_path);
  const YamlMap y(root, yaml_path);
  MapFile f;
  f.yaml_path = yaml_path;
  const std::string image = y.String("image");
  const double resolution = y.Number("resolution");
  if (!(resolution > 0))
    throw InputError(fmt::format("{} (line {}): resolution = {} must be > 0", yaml_path,
                                 y.Raw("resolution").Mark().line + 1, resolution));
  const std::vector<double> o = y.Numbers("origin");
  if (o.size() != 3)
    throw InputError(fmt::format("{} (line {}): origin must be [x, y, yaw], got {} numbers",
                                 yaml_path, y.Raw("origin").Mark().line + 1, o.size()));
  f.occupied_thresh = Threshold(y, "occupied_thresh", f.occupied_thresh);
  f.free_thresh = Threshold(y, "free_thresh", f.free_thresh);
  if (f.free_thresh > f.occupied_thresh)
    throw InputError(fmt::format("{} (line {}): free_thresh = {} is above occupied_thresh = {}",
                                 yaml_path, y.Raw("free_thresh").Mark().line + 1, f.free_thresh,
                                 f.occupied_thresh));
  f.negate = Negate(y);
  const std::string mode = y.String("mode", "trinary");
  if (mode != "trinary")
    throw InputError(fmt::format("{} (line {}): mode '{}' is not supported (only trinary)",
                                 yaml_path, y.Raw("mode").Mark().line + 1, mode));
  y.RejectUnknownKeys();
  const std::filesystem::path img_path =
      std::filesystem::path(yaml_path).parent_path() / std::filesystem::path(image);
  f.image_path = img_path.string();
  if (!std::filesystem::exists(img_path))
    throw InputError(fmt::format("{} (line {}): image '{}' not found", yaml_path,
                                 y.Raw("image").Mark().line + 1, f.image_path));
  std::string ext = img_path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const GreyImage img = ext == ".png" ? ReadPng(f.image_path) : ReadPgm(f.image_path);
  f.grid = GridFromImage(img, f, resolution, {o[0], o[1], o[2]});
  return f;
}

}  // namespace ugv
