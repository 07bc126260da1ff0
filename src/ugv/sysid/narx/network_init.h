#pragma once
// Non-iterative initialisation of wavelet and sigmoid networks (and of the
// linear map), for one output (fit.h gives the whole procedure):
//
//  - regressors centred and projected by PCA (nonlinearity.h);
//  - a pool of candidate units, the family's (NetworkUnits below): for
//    wavelet networks a dyadic lattice (Zhang 1997) of dilations
//    b_j = sqrt(q) 2^j / w (w: mean width of the projected data box) and
//    translations on the lattice nodes that hold data at level j, scaling
//    functions at the two coarsest levels (wavenet.cpp); for sigmoid networks
//    random ridge directions of slopes 0.5 .. 4 through random data points
//    (from the seed; sigmoidnet.cpp);
//  - orthogonal forward selection (forward_selection.h) of the units on top
//    of the linear part d + xq L; all coefficients then by least squares (QR).

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "ugv/core/rng.h"
#include "ugv/sysid/narx/nonlinearity.h"
#include "ugv/sysid/narx/nonlinearity_kind.h"
#include "ugv/sysid/narx/refine.h"

namespace ugv {

/// Projected regressors xq, one row per sample (row-major: a unit reads a row).
using ProjectedRegressors = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// One candidate unit; what the fields mean is the family's.
struct CandidateUnit {
  bool scaling = false;  ///< a unit of the family's first group (wavenet: a scaling function)
  double scalar = 0.0;   ///< wavenet: dilation b;  sigmoidnet: translation c
  Eigen::VectorXd vec;   ///< wavenet: translation c; sigmoidnet: dilation vector b
};

/// The units of one network family, as the initialisation needs them
/// (wavenet.cpp, sigmoidnet.cpp). A network's theta is laid out as
/// [d, L (q), {a_k, scalar_k, vec_k (q)} per unit], the units of the first
/// group (CandidateUnit::scaling) before the others.
class NetworkUnits {
 public:
  virtual ~NetworkUnits() = default;
  /// The candidate pool on the projected estimation regressors; `rng` is
  /// seeded from the fit's seed and the output.
  virtual std::vector<CandidateUnit> Candidates(const ProjectedRegressors& XQ, int max_candidates,
                                                Rng& rng) const = 0;
  /// The unit's value at one projected regressor xq (q values).
  virtual double Value(const CandidateUnit& c, const double* xq, int q) const = 0;
  /// The network of `first_group` units of the first group and
  /// `units - first_group` others with parameters `theta`.
  virtual std::unique_ptr<Nonlinearity> Make(RegressorProjection p, int first_group, int units,
                                             Eigen::VectorXd theta) const = 0;
};

struct NetworkInit {
  const NetworkUnits* units = nullptr;  ///< the family's units; nullptr: the linear map d + xq L
  int max_candidates = 700;
  std::uint64_t seed = 1;
  int output = 0;  ///< for the seed and progress reports
  const std::atomic<bool>* interrupt = nullptr;
  const std::function<void(const FitProgress&)>* progress = nullptr;
  int threads = 1;  ///< for the candidate columns and forward selection (same result for any)
};

/// The fit of one output by a network family (or, without `units`, the
/// linear map): the unit count chosen by ChooseUnits on the held-out tail of
/// each estimation experiment when p.units < 0, the initialisation, then,
/// with `refine` and iterations allowed, the refinement by prediction.
OutputFit FitNetworkOutput(const OutputFitProblem& p, const NetworkUnits* units, bool refine);

/// The map of `units` units (0: the linear part only) fitted to y ~ F(X).
std::unique_ptr<Nonlinearity> InitializeNetwork(const NetworkInit& init, const Eigen::MatrixXd& X,
                                                const Eigen::VectorXd& y, int units,
                                                const std::string& what);

/// The unit count (0 .. max_units, on a grid of about 20 counts) whose
/// initialised network has the smallest one-step RMSE on the held-out rows.
int ChooseUnits(const NetworkInit& init, const Eigen::MatrixXd& Xfit, const Eigen::VectorXd& yfit,
                const Eigen::MatrixXd& Xhold, const Eigen::VectorXd& yhold, int max_units,
                const std::string& what);

/// min |A x - b| by column-pivoting QR; throws InputError naming `what` if A is
/// rank deficient.
Eigen::VectorXd SolveLeastSquares(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                                  const std::string& what);

}  // namespace ugv
