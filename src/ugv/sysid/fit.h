#pragma once
// Estimation of ARX and NARX models (SPEC §4, thesis §2.3-2.4).
//
// ARX: per output, theta_i = argmin |Phi_i theta - y_i|^2 by column-pivoting
// Householder QR (never the normal equations).
//
// NARX, per output (outputs are fitted in parallel):
//  1. Non-iterative initialisation. Regressors are centred and projected by
//     PCA (nonlinearity.h). A pool of candidate units is built: for wavelet
//     networks a dyadic lattice of dilations b_j = sqrt(q) 2^j / w (w: width
//     of the projected data box) and translations on the lattice nodes that
//     hold data at level j; for sigmoid networks random ridge directions
//     through data points. Orthogonal forward selection (Chen, Billings, Luo
//     1989: greedy modified Gram-Schmidt, largest error reduction first) picks
//     the units on top of the linear part d + xq L; all coefficients then
//     follow by linear least squares (QR).
//  2. Refinement of all parameters (coefficients, dilations, translations,
//     linear part, offset) by Levenberg-Marquardt (Ceres) with analytic
//     Jacobians, on the one-step prediction error (focus prediction) or the
//     free-run simulation error (focus simulation: Jacobians by forward
//     sensitivities through the output feedback; outputs that feed each
//     other's regressors are refined together).
// Deterministic for a seed.

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "ugv/sysid/dataset.h"
#include "ugv/sysid/narx.h"
#include "ugv/sysid/regressors.h"

namespace ugv {

enum class NonlinearityType { kWavenet, kSigmoidnet, kLinear };
enum class Focus { kPrediction, kSimulation };

NonlinearityType ParseNonlinearityType(const std::string& text);
Focus ParseFocus(const std::string& text);
std::string ToString(NonlinearityType t);
std::string ToString(Focus f);

/// Reported from the fitting threads (the callback must be thread-safe).
struct FitProgress {
  std::string stage;  ///< "select" (forward selection), "lm-pred" / "lm-sim" (refinement by focus)
  int output = 0;     ///< first output of the group being fitted (0-based)
  int iteration = 0;
  double cost = 0.0;  ///< half sum of squared errors (refine), or residual norm^2 (select)
};

struct NarxFitOptions {
  NonlinearityType nonlinearity = NonlinearityType::kWavenet;
  /// Units per output (one value for all, or one per output); empty: chosen
  /// on a held-out tail of each estimation experiment, by the one-step RMSE
  /// (focus prediction) or by the free-run fit of fully refined trial models
  /// (focus simulation).
  std::vector<int> units;
  int max_units = 60;              ///< search bound when units are chosen
  double holdout_fraction = 0.25;  ///< tail of each estimation experiment held out for choosing
  int max_candidates = 700;        ///< candidate pool size for forward selection
  Focus focus = Focus::kPrediction;
  int max_iterations = 25;  ///< Levenberg-Marquardt iterations (0: initialisation only)
  std::uint64_t seed = 1;
  int threads = 2;
  const std::atomic<bool>* interrupt =
      nullptr;  ///< set (e.g. on Ctrl-C) to stop, keeping the best so far
  std::function<void(const FitProgress&)> progress;
};

struct FitSummary {
  std::vector<int> units;                ///< per output
  std::vector<std::string> termination;  ///< per refined group
  std::vector<int> iterations;
  std::vector<double> initial_cost;
  std::vector<double> final_cost;
  bool interrupted = false;
  double fit_time_s = 0.0;
};

/// ARX by least squares. Throws InputError for too few samples or a singular
/// (rank-deficient) regression.
NarxModel FitArx(const Dataset& estimation, const NarxOrders& orders);

/// NARX with the chosen nonlinearity. Throws InputError as FitArx does.
NarxModel FitNarx(const Dataset& estimation, const NarxOrders& orders,
                  const NarxFitOptions& options, FitSummary* summary = nullptr);

}  // namespace ugv
