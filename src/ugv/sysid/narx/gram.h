#pragma once
// Gram matrices A'A of tall matrices: the normal equations of the
// Levenberg-Marquardt refinement of large networks (normal_lm.h), where A is
// the Jacobian with the residuals as one more column, so that A'A holds J'J,
// J'r and r'r.
//
// The result depends on A alone: not on the thread count, nor on the CPU.
// Entry (i, j) is summed over the rows in blocks of kGramRowBlock rows: in a
// block row by row from zero, then the block sums added to the entry in block
// order. Threads own whole rows of 8 x 8 tiles of the result, so no sum is
// split between threads. The kernel is compiled for AVX-512, for AVX2 and for
// the baseline, and the CPU's version is chosen at run time; each lane of a
// vector does the same multiplications and additions in the same order, and
// the file is compiled without fused multiply-add (-ffp-contract=off), so
// every version gives the same bits (tests/sysid/narx/gram_test.cpp).

#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <vector>

namespace ugv {

/// Rows summed from zero before their sum is added to an entry of A'A.
constexpr Eigen::Index kGramRowBlock = 128;

/// A tall matrix stored by panels of kWidth columns, the kWidth numbers of a
/// row of a panel contiguous (the layout the Gram kernel reads). Columns past
/// cols() up to the end of the last panel are zero.
class PanelMatrix {
 public:
  static constexpr int kWidth = 8;
  PanelMatrix() = default;
  /// rows x cols, not initialised (the padding columns are zero).
  PanelMatrix(Eigen::Index rows, int cols);
  Eigen::Index rows() const { return rows_; }
  int cols() const { return cols_; }
  int panels() const { return (cols_ + kWidth - 1) / kWidth; }
  /// Rows r0 .. r0 + m - 1, columns 0 .. n - 1 from `src` (row-major, row t
  /// at src + t * ld), each value times `scale`.
  void SetRows(Eigen::Index r0, int m, int n, const double* src, Eigen::Index ld, double scale);
  double& operator()(Eigen::Index r, int c) { return data_[Offset(r, c)]; }
  double operator()(Eigen::Index r, int c) const { return data_[Offset(r, c)]; }
  /// Panel k: row r's kWidth numbers at [r * kWidth].
  const double* panel(int k) const {
    return data_.get() + static_cast<std::size_t>(k) * static_cast<std::size_t>(rows_) * kWidth;
  }

 private:
  std::size_t Offset(Eigen::Index r, int c) const {
    return (static_cast<std::size_t>(c / kWidth) * static_cast<std::size_t>(rows_) +
            static_cast<std::size_t>(r)) *
               kWidth +
           static_cast<std::size_t>(c % kWidth);
  }

  Eigen::Index rows_ = 0;
  int cols_ = 0;
  // Not a std::vector: a whole Jacobian need not be cleared before it is written.
  std::unique_ptr<double[]> data_;
};

/// The kernel versions; kAuto: the best the CPU has.
enum class GramKernel { kAuto, kBaseline, kAvx2, kAvx512 };

/// Whether the CPU (and the build) can run `k`.
bool GramKernelAvailable(GramKernel k);

/// A'A of a tall matrix given a chunk of rows at a time: every chunk but the
/// last a multiple of kGramRowBlock rows, the sum is that of all the rows at
/// once (the row blocks are the same).
class GramSum {
 public:
  explicit GramSum(int cols, GramKernel kernel = GramKernel::kAuto);
  /// Adds the first `rows` rows of `a` (cols() columns), on up to `threads` threads.
  void Add(const PanelMatrix& a, Eigen::Index rows, int threads);
  /// The sum so far (cols x cols, symmetric).
  Eigen::MatrixXd Result() const;
  void Clear();
  int cols() const { return cols_; }

 private:
  int cols_, panels_;
  GramKernel kernel_;
  std::vector<double> tiles_;  // tile (I, J), I <= J, at [(I * panels_ + J) * 64]
  Eigen::Index rows_ = 0;      // added so far
};

/// A'A (cols x cols, symmetric), on up to `threads` threads.
Eigen::MatrixXd Gram(const PanelMatrix& a, int threads, GramKernel kernel = GramKernel::kAuto);

}  // namespace ugv
