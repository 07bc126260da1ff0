#include "ugv/navigation/occupancy_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "ugv/core/error.h"

namespace ugv {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// The 1-D lower envelope of parabolas, d[q] = min_p (q - p)^2 + f[p], over the finite f[p]
// (Felzenszwalb and Huttenlocher); v and z are scratch of n and n + 1 entries.
void Transform1d(const float* f, int n, float* d, std::vector<int>& v, std::vector<float>& z) {
  int first = 0;
  while (first < n && !std::isfinite(f[first])) ++first;
  if (first == n) {
    std::fill(d, d + n, kInf);
    return;
  }
  std::size_t k = 0;
  v[0] = first;
  z[0] = -kInf;
  z[1] = kInf;
  const auto parabola = [&](int q) { return f[q] + static_cast<float>(q) * static_cast<float>(q); };
  for (int q = first + 1; q < n; ++q) {
    if (!std::isfinite(f[q])) continue;
    float s = 0.0f;
    for (;;) {  // z[0] = -inf ends the loop at k = 0
      const int p = v[k];
      s = (parabola(q) - parabola(p)) / (2.0f * static_cast<float>(q - p));
      if (s > z[k]) break;
      --k;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = kInf;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < static_cast<float>(q)) ++k;
    const float dq = static_cast<float>(q - v[k]);
    d[q] = dq * dq + f[v[k]];
  }
}

}  // namespace

GridIndex OccupancyGrid::CellOf(Vec2 p) const {
  const Vec2 local = origin.WorldToBody(p - origin.Position());
  return {static_cast<int>(std::floor(local.x / resolution_m)),
          static_cast<int>(std::floor(local.y / resolution_m))};
}

Vec2 OccupancyGrid::CentreOf(GridIndex c) const {
  const Vec2 local{(c.x + 0.5) * resolution_m, (c.y + 0.5) * resolution_m};
  return origin.Position() + origin.BodyToWorld(local);
}

OccupancyGrid MakeGrid(double resolution_m, const Pose2& origin, int width, int height,
                       CellState state) {
  UGV_DEMAND(resolution_m > 0 && width >= 0 && height >= 0);
  OccupancyGrid g;
  g.resolution_m = resolution_m;
  g.origin = origin;
  g.width = width;
  g.height = height;
  g.cells.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), state);
  return g;
}

void RasteriseCircles(OccupancyGrid& grid, std::span<const Obstacle> circles) {
  const double half = 0.5 * grid.resolution_m;
  for (const Obstacle& o : circles) {
    const GridIndex c = grid.CellOf(o.position_m);
    const int reach = static_cast<int>(std::ceil(o.radius_m / grid.resolution_m)) + 1;
    for (int dy = -reach; dy <= reach; ++dy)
      for (int dx = -reach; dx <= reach; ++dx) {
        const GridIndex k{c.x + dx, c.y + dy};
        if (!grid.Contains(k)) continue;
        // Distance from the circle's centre to the cell's square (in the grid's frame).
        const Vec2 rel = grid.origin.WorldToBody(o.position_m - grid.CentreOf(k));
        const double ex = std::max(0.0, std::fabs(rel.x) - half);
        const double ey = std::max(0.0, std::fabs(rel.y) - half);
        if (dx == 0 && dy == 0 ? true : std::hypot(ex, ey) <= o.radius_m)
          grid.cells[grid.Index(k)] = CellState::kOccupied;
      }
  }
}

std::vector<float> SquaredDistanceTransform(int width, int height, const std::vector<bool>& seed) {
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  std::vector<float> d(n, kInf);
  for (std::size_t i = 0; i < n; ++i)
    if (seed[i]) d[i] = 0.0f;
  const int longest = std::max(width, height);
  std::vector<int> v(static_cast<std::size_t>(longest));
  std::vector<float> z(static_cast<std::size_t>(longest) + 1);
  std::vector<float> f(static_cast<std::size_t>(longest)), out(static_cast<std::size_t>(longest));
  for (int x = 0; x < width; ++x) {  // columns
    for (int y = 0; y < height; ++y) f[static_cast<std::size_t>(y)] = d[y * width + x];
    Transform1d(f.data(), height, out.data(), v, z);
    for (int y = 0; y < height; ++y) d[y * width + x] = out[static_cast<std::size_t>(y)];
  }
  for (int y = 0; y < height; ++y) {  // rows
    float* row = d.data() + static_cast<std::size_t>(y) * width;
    std::copy(row, row + width, f.begin());
    Transform1d(f.data(), width, row, v, z);
  }
  return d;
}

double Costmap::DistanceAt(Vec2 p) const {
  const GridIndex c = grid.CellOf(p);
  if (!grid.Contains(c)) return std::numeric_limits<double>::infinity();
  return distance_m[grid.Index(c)];
}

Costmap Inflate(OccupancyGrid grid, const InflationParams& p) {
  Costmap m;
  m.params = p;
  const std::size_t n = grid.cells.size();
  std::vector<bool> occupied(n);
  for (std::size_t i = 0; i < n; ++i) occupied[i] = grid.cells[i] == CellState::kOccupied;
  const std::vector<float> d2 = SquaredDistanceTransform(grid.width, grid.height, occupied);
  m.distance_m.resize(n);
  m.cost.resize(n);
  const double half = 0.5 * grid.resolution_m;
  const double r_infl = p.inscribed_radius_m + p.inflation_margin_m;
  for (std::size_t i = 0; i < n; ++i) {
    const double d =
        occupied[i]
            ? 0.0
            : std::max(0.0, std::sqrt(static_cast<double>(d2[i])) * grid.resolution_m - half);
    m.distance_m[i] = static_cast<float>(d);
    std::uint8_t c = kCostFree;
    if (occupied[i])
      c = kCostLethal;
    else if (d <= p.inscribed_radius_m)
      c = kCostInscribed;
    else if (d <= r_infl)
      c = static_cast<std::uint8_t>(std::lround(
          kCostMaxInflated * std::exp(-p.cost_scaling_factor * (d - p.inscribed_radius_m))));
    if (grid.cells[i] == CellState::kUnknown && c < kCostInscribed) c = kCostUnknown;
    m.cost[i] = c;
  }
  m.grid = std::move(grid);
  return m;
}

}  // namespace ugv
