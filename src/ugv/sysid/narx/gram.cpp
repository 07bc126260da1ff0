#include "ugv/sysid/narx/gram.h"

#include <algorithm>
#include <cstring>
#include <vector>

#include "ugv/core/error.h"
#include "ugv/core/parallel.h"

namespace ugv {

PanelMatrix::PanelMatrix(Eigen::Index rows, int cols) : rows_(rows), cols_(cols) {
  UGV_DEMAND(rows >= 0 && cols >= 0);
  const std::size_t size =
      static_cast<std::size_t>(panels()) * static_cast<std::size_t>(rows) * kWidth;
  data_.reset(new double[size]);
  for (Eigen::Index r = 0; r < rows; ++r)
    for (int c = cols; c < panels() * kWidth; ++c) (*this)(r, c) = 0.0;
}

void PanelMatrix::SetRows(Eigen::Index r0, int m, int n, const double* src, Eigen::Index ld,
                          double scale) {
  UGV_DEMAND(r0 >= 0 && m >= 0 && r0 + m <= rows_ && n >= 0 && n <= cols_);
  for (int c0 = 0; c0 < n; c0 += kWidth) {
    double* dst = data_.get() + Offset(r0, c0);
    const int w = std::min(kWidth, n - c0);
    for (int t = 0; t < m; ++t)
      for (int c = 0; c < w; ++c) dst[t * kWidth + c] = scale * src[t * ld + c0 + c];
  }
}

namespace {

constexpr int kW = PanelMatrix::kWidth;
constexpr int kTileSize = kW * kW;

/// L doubles in one vector (GCC's generic vectors, lowered to the target's registers).
template <int L>
struct Lanes {
  typedef double type __attribute__((vector_size(8 * L)));
};

/// Adds to the 8 x 8 tiles out[0 .. kNp) (row-major) the sums over `rows`
/// rows of a[r][i] b_q[r][j], a and b_q being panels from one row block: per
/// tile row i a running sum from zero for each entry, row by row. kMr tile
/// rows at a time, L lanes per vector; neither changes a single operation.
template <int L, int kMr, int kNp>
[[gnu::always_inline]] inline void AddTiles(const double* a, const double* const* b,
                                            Eigen::Index rows, double* const* out) {
  using V = typename Lanes<L>::type;
  constexpr int kNv = kW / L;     // vectors per panel row
  constexpr int kNc = kNp * kNv;  // vectors per tile row
  for (int h = 0; h < kW; h += kMr) {
    V acc[kMr][kNc] = {};
    for (Eigen::Index r = 0; r < rows; ++r) {
      V bv[kNc];
      for (int c = 0; c < kNc; ++c)
        std::memcpy(&bv[c], b[c / kNv] + r * kW + (c % kNv) * L, sizeof(V));
      const double* ar = a + r * kW + h;
      for (int k = 0; k < kMr; ++k)
        for (int c = 0; c < kNc; ++c) acc[k][c] += ar[k] * bv[c];
    }
    for (int k = 0; k < kMr; ++k)
      for (int c = 0; c < kNc; ++c) {
        double* o = out[c / kNv] + (h + k) * kW + (c % kNv) * L;
        V v;
        std::memcpy(&v, o, sizeof v);
        v += acc[k][c];
        std::memcpy(o, &v, sizeof v);
      }
  }
}

/// Tiles (a, b[0]) and, with nb = 2, (a, b[1]).
using TileFn = void (*)(const double* a, const double* const* b, int nb, Eigen::Index rows,
                        double* const* out);

// The register blocks fit each target's registers: 16 accumulators of 8
// lanes with AVX-512 (32 registers), 8 of 4 with AVX2 and 8 of 2 with SSE2
// (16 registers).
void TilesBaseline(const double* a, const double* const* b, int nb, Eigen::Index rows,
                   double* const* out) {
  for (int q = 0; q < nb; ++q) AddTiles<2, 2, 1>(a, b + q, rows, out + q);
}

#if defined(__x86_64__) && defined(__GNUC__)
[[gnu::target("avx2")]] void TilesAvx2(const double* a, const double* const* b, int nb,
                                       Eigen::Index rows, double* const* out) {
  for (int q = 0; q < nb; ++q) AddTiles<4, 4, 1>(a, b + q, rows, out + q);
}

[[gnu::target("avx512f")]] void TilesAvx512(const double* a, const double* const* b, int nb,
                                            Eigen::Index rows, double* const* out) {
  if (nb == 2)
    AddTiles<8, 8, 2>(a, b, rows, out);
  else
    AddTiles<8, 8, 1>(a, b, rows, out);
}
#endif

TileFn Kernel(GramKernel k) {
  if (k == GramKernel::kAuto) {
    for (GramKernel best : {GramKernel::kAvx512, GramKernel::kAvx2})
      if (GramKernelAvailable(best)) return Kernel(best);
    return TilesBaseline;
  }
  UGV_DEMAND(GramKernelAvailable(k));
#if defined(__x86_64__) && defined(__GNUC__)
  if (k == GramKernel::kAvx512) return TilesAvx512;
  if (k == GramKernel::kAvx2) return TilesAvx2;
#endif
  return TilesBaseline;
}

/// First tile rows of `parts` ranges of about equal work (tile row i has n - i tiles).
std::vector<int> SplitTileRows(int n, int parts) {
  const double total = 0.5 * n * (n + 1.0);
  std::vector<int> start{0};
  double done = 0.0;
  for (int i = 0; i < n && static_cast<int>(start.size()) < parts; ++i) {
    done += n - i;
    if (done >= total * static_cast<double>(start.size()) / parts) start.push_back(i + 1);
  }
  while (static_cast<int>(start.size()) <= parts) start.push_back(n);
  return start;
}

}  // namespace

bool GramKernelAvailable(GramKernel k) {
  switch (k) {
    case GramKernel::kAuto:
    case GramKernel::kBaseline:
      return true;
#if defined(__x86_64__) && defined(__GNUC__)
    case GramKernel::kAvx2:
      return __builtin_cpu_supports("avx2");
    case GramKernel::kAvx512:
      return __builtin_cpu_supports("avx512f");
#endif
    default:
      return false;
  }
}

GramSum::GramSum(int cols, GramKernel kernel)
    : cols_(cols),
      panels_((cols + kW - 1) / kW),
      kernel_(kernel),
      tiles_(static_cast<std::size_t>(panels_) * static_cast<std::size_t>(panels_) * kTileSize,
             0.0) {
  UGV_DEMAND(cols >= 0);
}

void GramSum::Clear() {
  std::fill(tiles_.begin(), tiles_.end(), 0.0);
  rows_ = 0;
}

void GramSum::Add(const PanelMatrix& a, Eigen::Index rows, int threads) {
  UGV_DEMAND(a.cols() == cols_ && rows >= 0 && rows <= a.rows());
  UGV_DEMAND(rows_ % kGramRowBlock == 0);  // the earlier chunks end on a row block
  const TileFn tiles = Kernel(kernel_);
  const int np = panels_;
  const int parts = std::max(1, std::min(threads, np));
  const std::vector<int> start = SplitTileRows(np, parts);
  RunParallel(parts, parts, [&](int part) {
    const auto first = start[static_cast<std::size_t>(part)];
    const auto last = start[static_cast<std::size_t>(part) + 1];
    for (Eigen::Index r0 = 0; r0 < rows; r0 += kGramRowBlock) {
      const Eigen::Index block = std::min(kGramRowBlock, rows - r0);
      for (int i = first; i < last; ++i) {
        const double* pa = a.panel(i) + r0 * kW;
        for (int j = i; j < np; j += 2) {
          const int nb = std::min(2, np - j);
          const double* pb[2] = {a.panel(j) + r0 * kW, a.panel(j + nb - 1) + r0 * kW};
          double* out[2] = {
              tiles_.data() + (static_cast<std::size_t>(i) * np + j) * kTileSize,
              tiles_.data() + (static_cast<std::size_t>(i) * np + j + nb - 1) * kTileSize};
          tiles(pa, pb, nb, block, out);
        }
      }
    }
  });
  rows_ += rows;
}

Eigen::MatrixXd GramSum::Result() const {
  const int m = cols_;
  Eigen::MatrixXd g(m, m);
  for (int i = 0; i < m; ++i)
    for (int j = i; j < m; ++j) {
      const std::size_t t =
          static_cast<std::size_t>(i / kW) * panels_ + static_cast<std::size_t>(j / kW);
      g(i, j) = g(j, i) = tiles_[t * kTileSize + static_cast<std::size_t>((i % kW) * kW + j % kW)];
    }
  return g;
}

Eigen::MatrixXd Gram(const PanelMatrix& a, int threads, GramKernel kernel) {
  GramSum sum(a.cols(), kernel);
  sum.Add(a, a.rows(), threads);
  return sum.Result();
}

}  // namespace ugv
