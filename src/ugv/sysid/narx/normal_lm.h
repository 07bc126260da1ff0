#pragma once
// Levenberg-Marquardt on the normal equations for tall dense least-squares
// problems, min_theta 1/2 |r(theta)|^2 with many more residuals than
// parameters: the one-step refinement of maps above kNormalEquationsAbove
// parameters (refine.h). It is the algorithm of the Ceres solve RunLm makes
// for such problems (lm_run.h: Ceres 2.1's trust-region minimizer with the
// Levenberg-Marquardt strategy, Jacobi scaling, dense normal Cholesky and
// RunLm's tolerances), step for step, computed differently:
//  - [J r]'[J r] (J'J, J'r and r'r) is formed by gram.h, vectorised and on
//    `threads` threads, once per Jacobian; Ceres forms J'J again for every
//    trial step, on one thread;
//  - residuals and Jacobian rows are evaluated in blocks of rows on `threads`
//    threads, the cost summed over the blocks in order; the Jacobian is never
//    held whole: a chunk of rows at a time is evaluated and added to the Gram
//    sums;
//  - the model cost change of a step comes from J'J rather than from J;
//  - after the last iteration the Jacobian is not evaluated (Ceres evaluates
//    it, and would stop with a failure if it alone were not finite).
// The result does not depend on the thread count. In exact arithmetic the
// iterates are Ceres's; in floating point the sums run in another order, so
// they differ from Ceres's by rounding.

#include <Eigen/Core>

#include "ugv/sysid/narx/gram.h"
#include "ugv/sysid/narx/lm_run.h"

namespace ugv {

/// Residuals r(theta) of many rows, evaluated by blocks of rows.
class DenseResiduals {
 public:
  virtual ~DenseResiduals() = default;
  virtual Eigen::Index rows() const = 0;
  virtual int parameters() const = 0;
  /// Residuals of rows [begin, end) at theta into r[0 .. end - begin); with a
  /// `jacobian`, their derivatives dr/dtheta into its rows from `first_row`
  /// on, columns 0 .. parameters() - 1. False if any value is not finite.
  /// Called from several threads at once, for disjoint rows.
  virtual bool Evaluate(const double* theta, Eigen::Index begin, Eigen::Index end, double* r,
                        PanelMatrix* jacobian, Eigen::Index first_row) const = 0;
};

/// Minimises from `theta`, which holds the best accepted iterate at every
/// call of `monitor` and on return, and the start again when the solve
/// fails (as RunLm's parameter blocks do).
RefineResult RunNormalLm(const DenseResiduals& problem, Eigen::VectorXd& theta, int max_iterations,
                         int threads, LmMonitor* monitor);

}  // namespace ugv
