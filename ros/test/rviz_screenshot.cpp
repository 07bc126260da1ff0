// RViz renders ros/rviz/ugv.rviz (rviz_screenshot.test: mission.launch rviz:=true
// on a mission with obstacle radii, under an Xvfb of its own from
// scripts/rostest_env.py). Every 2 s the test takes a screenshot of the whole
// screen (xwd -root) until one shows, inside RViz's 3-D view:
//  - the view itself: the configured background colour (48, 48, 48), in regions
//    of >= 400 pixels (the grid cells), covers >= 20 % of the screen (not a blank
//    or black screen); the checks below look inside those regions' bounding box;
//  - one magenta blob (markers_node's obstacle colour) per obstacle of the
//    mission, each at its place and of its size: matched by size to the radii,
//    the blob centres fit the obstacles' positions through one scale and offset
//    (a top-down view: x to the right, y up) to within 5 cm, and each blob's area
//    is that of a disc of the obstacle's radius to within 35 %;
//  - one orange blob (the robot marker) whose centre, through the same fit, lies
//    within 0.3 m of the latest odometry/filtered pose;
//  - the planned path (apf_node's /plan, drawn cyan (0, 255, 255) by the config): at
//    least 200 cyan pixels, 80 % of them within 0.1 m of the latest plan through the fit.
// The last screenshot is written as a PNG (~screenshot) either way. With ~skip set
// (rostest_env.py: Xvfb, xwd or rviz missing) the test is skipped with that reason.
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <yaml-cpp/yaml.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <numeric>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "ros_util.h"
#include "test_util.h"

namespace {

struct Image {
  int width = 0, height = 0;
  std::vector<std::array<std::uint8_t, 3>> rgb;  // row-major
  const std::array<std::uint8_t, 3>& at(int x, int y) const {
    return rgb[static_cast<std::size_t>(y) * width + x];
  }
};

/// The screen as `xwd -root -silent` dumps it (ZPixmap, TrueColor, 24 or 32 bits per pixel).
bool ReadXwd(const std::string& data, Image* out, std::string* why) {
  auto u32 = [&](std::size_t i, bool big) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(data.data()) + 4 * i;
    return big ? (std::uint32_t(p[0]) << 24 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 8 |
                  p[3])
               : (std::uint32_t(p[3]) << 24 | std::uint32_t(p[2]) << 16 | std::uint32_t(p[1]) << 8 |
                  p[0]);
  };
  if (data.size() < 100) return *why = "xwd wrote " + std::to_string(data.size()) + " bytes", false;
  const bool big = u32(1, true) == 7;  // file_version
  if (u32(1, big) != 7) return *why = "not an XWD file (version)", false;
  const std::uint32_t header_size = u32(0, big), format = u32(2, big), width = u32(4, big),
                      height = u32(5, big);
  const std::uint32_t byte_order = u32(7, big), bpp = u32(11, big), bytes_per_line = u32(12, big);
  const std::uint32_t masks[3] = {u32(14, big), u32(15, big), u32(16, big)}, ncolors = u32(19, big);
  if (format != 2 || (bpp != 24 && bpp != 32) || masks[0] == 0 || masks[1] == 0 || masks[2] == 0)
    return *why = "unsupported XWD layout (format " + std::to_string(format) + ", " +
                  std::to_string(bpp) + " bpp)",
           false;
  const std::size_t offset = header_size + 12u * ncolors;
  if (data.size() < offset + static_cast<std::size_t>(bytes_per_line) * height)
    return *why = "truncated XWD file", false;
  out->width = static_cast<int>(width);
  out->height = static_cast<int>(height);
  out->rgb.assign(static_cast<std::size_t>(width) * height, {});
  const std::size_t bytes = bpp / 8;
  for (std::uint32_t y = 0; y < height; ++y)
    for (std::uint32_t x = 0; x < width; ++x) {
      const auto* p = reinterpret_cast<const std::uint8_t*>(data.data()) + offset +
                      y * bytes_per_line + x * bytes;
      std::uint32_t v = 0;
      for (std::size_t k = 0; k < bytes; ++k)
        v |= std::uint32_t(p[k]) << (8 * (byte_order == 0 ? k : bytes - 1 - k));  // 0: LSBFirst
      auto& px = out->rgb[static_cast<std::size_t>(y) * width + x];
      for (int c = 0; c < 3; ++c) {
        const int shift = __builtin_ctz(masks[c]);
        px[c] = static_cast<std::uint8_t>((v & masks[c]) >> shift);
      }
    }
  return true;
}

bool Screenshot(Image* out, std::string* why) {
  FILE* pipe = popen("xwd -root -silent 2>/dev/null", "r");
  if (!pipe) return *why = "cannot run xwd", false;
  std::string data;
  char buf[65536];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) data.append(buf, n);
  const int rc = pclose(pipe);
  if (rc != 0)
    return *why = "xwd failed (status " + std::to_string(rc) + ", DISPLAY unset?)", false;
  return ReadXwd(data, out, why);
}

void WritePng(const Image& im, const std::string& path) {
  std::vector<std::uint8_t> raw;
  raw.reserve(static_cast<std::size_t>(im.height) * (3 * im.width + 1));
  for (int y = 0; y < im.height; ++y) {
    raw.push_back(0);  // filter: none
    for (int x = 0; x < im.width; ++x)
      raw.insert(raw.end(), im.at(x, y).begin(), im.at(x, y).end());
  }
  uLongf size = compressBound(raw.size());
  std::vector<std::uint8_t> z(size);
  if (compress2(z.data(), &size, raw.data(), raw.size(), 6) != Z_OK) return;
  z.resize(size);
  std::ofstream f(path, std::ios::binary);
  auto be32 = [](std::uint32_t v) {
    return std::string{char(v >> 24), char(v >> 16), char(v >> 8), char(v)};
  };
  auto chunk = [&](const char* type, const std::string& body) {
    const std::string tb = std::string(type, 4) + body;
    f << be32(static_cast<std::uint32_t>(body.size())) << tb
      << be32(crc32(0, reinterpret_cast<const Bytef*>(tb.data()), static_cast<uInt>(tb.size())));
  };
  f << "\x89PNG\r\n\x1a\n";
  chunk("IHDR", be32(im.width) + be32(im.height) + std::string{8, 2, 0, 0, 0});  // 8-bit RGB
  chunk("IDAT", std::string(z.begin(), z.end()));
  chunk("IEND", "");
}

struct Blob {
  std::size_t area = 0;
  double u = 0.0, v = 0.0;  // centre, pixels
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

/// 4-connected components of the pixels `in` marks, within [x0, x1) x [y0, y1).
template <typename In>
std::vector<Blob> Blobs(const Image& im, int x0, int y0, int x1, int y1, In in) {
  std::vector<char> seen(im.rgb.size(), 0);
  std::vector<Blob> blobs;
  std::vector<std::pair<int, int>> stack;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      if (seen[static_cast<std::size_t>(y) * im.width + x] || !in(im.at(x, y))) continue;
      Blob b;
      b.x0 = b.x1 = x;
      b.y0 = b.y1 = y;
      stack.assign(1, {x, y});
      seen[static_cast<std::size_t>(y) * im.width + x] = 1;
      while (!stack.empty()) {
        const auto [px, py] = stack.back();
        stack.pop_back();
        ++b.area;
        b.u += px;
        b.v += py;
        b.x0 = std::min(b.x0, px), b.x1 = std::max(b.x1, px), b.y0 = std::min(b.y0, py),
        b.y1 = std::max(b.y1, py);
        const int nx[4] = {px + 1, px - 1, px, px}, ny[4] = {py, py, py + 1, py - 1};
        for (int k = 0; k < 4; ++k) {
          if (nx[k] < x0 || nx[k] >= x1 || ny[k] < y0 || ny[k] >= y1) continue;
          const std::size_t i = static_cast<std::size_t>(ny[k]) * im.width + nx[k];
          if (seen[i] || !in(im.rgb[i])) continue;
          seen[i] = 1;
          stack.push_back({nx[k], ny[k]});
        }
      }
      b.u /= static_cast<double>(b.area);
      b.v /= static_cast<double>(b.area);
      blobs.push_back(b);
    }
  return blobs;
}

using Px = std::array<std::uint8_t, 3>;
bool Background(const Px& p) { return p[0] == 48 && p[1] == 48 && p[2] == 48; }  // ugv.rviz
// markers_node's colours as RViz shades them (lighting scales all channels alike).
bool Magenta(const Px& p) {  // obstacles (0.85, 0.1, 0.85)
  const int r = p[0], g = p[1], b = p[2];
  return r >= 100 && b >= 100 && 10 * g <= 4 * std::min(r, b) &&
         20 * std::abs(r - b) <= 7 * std::max(r, b);
}
bool Orange(const Px& p) {  // robot (1.0, 0.55, 0.0)
  const int r = p[0], g = p[1], b = p[2];
  return r >= 120 && 10 * g >= 4 * r && 10 * g <= 7 * r && 5 * b <= r;
}

bool Cyan(const Px& p) { return p[0] <= 60 && p[1] >= 200 && p[2] >= 200; }  // the plan

struct Obstacle {
  double x, y, r;
};

struct Verdict {
  bool ok = false;
  std::string why;
  // The view's box and the fit u = a + s x, v = c - s y (when the obstacles matched).
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  double a = 0, s = 0, c = 0;
};

double SegmentDistance(double x, double y, const ugv_bridge::PathPoint& p,
                       const ugv_bridge::PathPoint& q) {
  const double dx = q.x_m - p.x_m, dy = q.y_m - p.y_m, l2 = dx * dx + dy * dy;
  const double t = l2 > 0 ? std::clamp(((x - p.x_m) * dx + (y - p.y_m) * dy) / l2, 0.0, 1.0) : 0.0;
  return std::hypot(x - (p.x_m + t * dx), y - (p.y_m + t * dy));
}

// The plan on screen: cyan pixels in the view, most of them on the plan through the fit.
Verdict CheckPath(const Image& im, Verdict v, const std::vector<ugv_bridge::PathPoint>& plan) {
  std::size_t cyan = 0, on = 0;
  for (int y = v.y0; y < v.y1; ++y)
    for (int x = v.x0; x < v.x1; ++x) {
      if (!Cyan(im.at(x, y))) continue;
      ++cyan;
      const double wx = (x - v.a) / v.s, wy = (v.c - y) / v.s;
      double d = 1e9;
      for (std::size_t k = 1; k < plan.size(); ++k)
        d = std::min(d, SegmentDistance(wx, wy, plan[k - 1], plan[k]));
      on += d <= 0.1;
    }
  std::ostringstream why;
  why << v.why << "; plan: " << cyan << " cyan pixels, " << on << " within 0.1 m of the plan ("
      << plan.size() << " points)";
  v.ok = cyan >= 200 && 10 * on >= 8 * cyan;
  v.why = why.str();
  return v;
}

Verdict Check(const Image& im, const std::vector<Obstacle>& obstacles,
              const ugv_bridge::Pose& robot_pose, std::size_t min_blob) {
  std::ostringstream why;
  // The 3-D view: the regions of the background colour, which the grid lines cut into
  // cells (the colour swatch in the Displays panel is smaller than one).
  int x0 = im.width, y0 = im.height, x1 = 0, y1 = 0;
  std::size_t area = 0;
  for (const Blob& b : Blobs(im, 0, 0, im.width, im.height, Background)) {
    if (b.area < 400) continue;
    area += b.area;
    x0 = std::min(x0, b.x0), y0 = std::min(y0, b.y0), x1 = std::max(x1, b.x1 + 1),
    y1 = std::max(y1, b.y1 + 1);
  }
  const double share = static_cast<double>(area) / static_cast<double>(im.rgb.size());
  if (share < 0.2) {
    why << "the background colour (48, 48, 48) covers " << 100 * share
        << " % of the screen (< 20 %): RViz's 3-D view is not there";
    return {false, why.str()};
  }
  std::vector<Blob> magenta, orange;
  for (const Blob& b : Blobs(im, x0, y0, x1, y1, Magenta))
    if (b.area >= min_blob) magenta.push_back(b);
  for (const Blob& b : Blobs(im, x0, y0, x1, y1, Orange))
    if (b.area >= min_blob) orange.push_back(b);
  why << "view " << (x1 - x0) << "x" << (y1 - y0) << " at (" << x0 << ", " << y0 << "); "
      << magenta.size() << " magenta blobs (obstacles: " << obstacles.size() << "), "
      << orange.size() << " orange (robot: 1)";
  if (magenta.size() != obstacles.size() || orange.size() != 1) return {false, why.str()};

  // Match by size (the radii are distinct) and fit u = a + s x, v = c - s y.
  std::vector<std::size_t> by_radius(obstacles.size()), by_area(magenta.size());
  std::iota(by_radius.begin(), by_radius.end(), 0);
  std::iota(by_area.begin(), by_area.end(), 0);
  std::sort(by_radius.begin(), by_radius.end(),
            [&](auto i, auto j) { return obstacles[i].r > obstacles[j].r; });
  std::sort(by_area.begin(), by_area.end(),
            [&](auto i, auto j) { return magenta[i].area > magenta[j].area; });
  double mx = 0, my = 0, mu = 0, mv = 0;
  const double n = static_cast<double>(obstacles.size());
  for (std::size_t k = 0; k < obstacles.size(); ++k) {
    mx += obstacles[by_radius[k]].x / n, my += obstacles[by_radius[k]].y / n;
    mu += magenta[by_area[k]].u / n, mv += magenta[by_area[k]].v / n;
  }
  double num = 0, den = 0;
  for (std::size_t k = 0; k < obstacles.size(); ++k) {
    const Obstacle& o = obstacles[by_radius[k]];
    const Blob& b = magenta[by_area[k]];
    num += (o.x - mx) * (b.u - mu) - (o.y - my) * (b.v - mv);
    den += (o.x - mx) * (o.x - mx) + (o.y - my) * (o.y - my);
  }
  const double s = num / den, a = mu - s * mx, c = mv + s * my;
  why << "; fit " << s << " px/m";
  if (!(s > 10.0)) return {false, why.str() + ": the blobs do not lie like the obstacles"};
  bool ok = true;
  for (std::size_t k = 0; k < obstacles.size(); ++k) {
    const Obstacle& o = obstacles[by_radius[k]];
    const Blob& b = magenta[by_area[k]];
    const double err_m = std::hypot(b.u - (a + s * o.x), b.v - (c - s * o.y)) / s;
    const double disc = M_PI * (o.r * s) * (o.r * s);
    const double area_ratio = static_cast<double>(b.area) / disc;
    why << "; obstacle (" << o.x << ", " << o.y << ") r " << o.r << ": " << 100 * err_m
        << " cm off, area x" << area_ratio;
    ok = ok && err_m <= 0.05 && std::abs(area_ratio - 1.0) <= 0.35;
  }
  const double rx = (orange[0].u - a) / s, ry = (c - orange[0].v) / s;
  const double robot_err = std::hypot(rx - robot_pose.x_m, ry - robot_pose.y_m);
  why << "; robot blob at (" << rx << ", " << ry << "), estimate (" << robot_pose.x_m << ", "
      << robot_pose.y_m << ")";
  ok = ok && robot_err <= 0.3;
  return {ok, why.str(), x0, y0, x1, y1, a, s, c};
}

TEST(Rviz, ScreenshotShowsTheObstaclesTheRobotAndThePlan) {
  ros::NodeHandle nh, pnh("~");
  const std::string skip = ugv_ros::Param<std::string>(pnh, "skip", "");
  if (!skip.empty()) GTEST_SKIP() << "RViz screenshot test skipped: " << skip;
  const std::string mission_file = ugv_ros::Param<std::string>(pnh, "mission", "");
  const std::string png = ugv_ros::Param<std::string>(pnh, "screenshot", "");
  const double timeout_s = ugv_ros::NumberParam(pnh, "timeout", 40.0);
  const std::size_t min_blob = static_cast<std::size_t>(ugv_ros::NumberParam(pnh, "min_blob", 30));
  std::vector<Obstacle> obstacles;
  for (const YAML::Node& o : YAML::LoadFile(mission_file)["obstacles"])
    obstacles.push_back({o["x_m"].as<double>(), o["y_m"].as<double>(), o["radius_m"].as<double>()});
  ASSERT_GE(obstacles.size(), 2u);
  for (std::size_t i = 0; i < obstacles.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      ASSERT_GT(std::abs(obstacles[i].r - obstacles[j].r), 0.02)
          << "the test matches obstacles by radius";

  std::mutex mu;
  std::optional<ugv_bridge::Pose> pose;
  std::vector<ugv_bridge::PathPoint> plan;
  ros::Subscriber plan_sub =
      nh.subscribe<nav_msgs::Path>("plan", 10, [&](const nav_msgs::Path::ConstPtr& m) {
        std::lock_guard<std::mutex> l(mu);
        plan.clear();
        for (const auto& p : m->poses) plan.push_back({p.pose.position.x, p.pose.position.y});
      });
  ros::Subscriber sub = nh.subscribe<nav_msgs::Odometry>(
      "odometry/filtered", 10, [&](const nav_msgs::Odometry::ConstPtr& m) {
        std::lock_guard<std::mutex> l(mu);
        pose = ugv_ros::PoseFromMsg(m->pose.pose);
      });
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(timeout_s);
  Verdict v{false, "no screenshot"};
  Image shot;
  int shots = 0;
  while (ros::ok() && ros::WallTime::now() < end) {
    ros::WallDuration(2.0).sleep();
    ugv_bridge::Pose at;
    std::vector<ugv_bridge::PathPoint> path;
    {
      std::lock_guard<std::mutex> l(mu);
      if (!pose || plan.size() < 2) {
        v.why = !pose ? "no odometry/filtered yet" : "no plan yet";
        continue;
      }
      at = *pose;
      path = plan;
    }
    std::string why;
    if (!Screenshot(&shot, &why)) {
      v = {false, why};
      continue;
    }
    ++shots;
    v = Check(shot, obstacles, at, min_blob);
    if (v.ok) v = CheckPath(shot, v, path);
    if (v.ok) break;
  }
  if (!png.empty() && shots > 0) WritePng(shot, png);
  std::printf("rviz_screenshot: %d screenshots, last: %s\n", shots, v.why.c_str());
  EXPECT_TRUE(v.ok) << v.why << (png.empty() ? "" : "; screenshot " + png);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "rviz_screenshot_test");
  ros::AsyncSpinner spinner(1);
  spinner.start();
  return RUN_ALL_TESTS();
}
