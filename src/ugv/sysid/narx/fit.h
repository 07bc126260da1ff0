#pragma once
// Estimation of ARX and NARX models (thesis §2.3-2.4; docs/identification.md).
//
// Every estimator works on internally scaled data (scaling.h) and returns the
// model in the data's units, with the envelope of the estimation outputs
// (narx.h) that marks a free run as diverged.
//
// ARX: per output, least squares by column-pivoting Householder QR (never the
// normal equations), with an intercept unless asked not to (MATLAB's `arx`
// has none; data with an operating point far from zero needs one).
//
// NARX, per output (outputs are fitted in parallel):
//  1. Initialisation without iteration: networks by candidate pools and
//     orthogonal forward selection (network_init.h); polynomials by FROLS
//     (frols.h).
//  2. Refinement (refine.h): focus prediction by Levenberg-Marquardt on the
//     one-step error (networks); focus simulation by multiple-shooting
//     Levenberg-Marquardt on the free-run error of the head of each
//     estimation experiment, with early stopping on its held-out tail.
//  3. The divergence guard: the model's free run on the estimation data must
//     stay finite and inside the output envelope. Otherwise the refinement
//     steps back to the last iterate that does; failing that, smaller
//     networks are tried; a fit that cannot be made bounded is refused
//     (InputError) rather than returned.
// Deterministic for a seed. `threads`: the outputs (groups) are fitted in
// parallel, and each output's candidate pool, forward selection and, above
// kNormalEquationsAbove parameters, its one-step refinement (normal_lm.h) run
// on the threads in fixed blocks combined in a fixed order, so that they give
// the same numbers for any thread count (smaller refinements pass the threads
// to Ceres, as before).

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/narx/narx.h"
#include "ugv/sysid/narx/nonlinearity.h"
#include "ugv/sysid/narx/refine.h"
#include "ugv/sysid/narx/regressors.h"
#include "ugv/sysid/polynomial/frols.h"

namespace ugv {

enum class Focus { kPrediction, kSimulation };

/// "prediction" or "simulation"; throws InputError naming `where` for anything else.
Focus ParseFocus(const std::string& text, const std::string& where = "focus");
std::string ToString(Focus f);

struct NarxFitOptions {
  NonlinearityType nonlinearity = NonlinearityType::kWavenet;
  /// Units per output (one value for all, or one per output); empty: chosen
  /// on a held-out tail of each estimation experiment, by the one-step RMSE
  /// (focus prediction) or by the free-run fit of fully refined trial models
  /// (focus simulation). Not used by polynomials (FROLS chooses the terms).
  std::vector<int> units;
  int max_units = 60;              ///< search bound when units are chosen
  double holdout_fraction = 0.25;  ///< tail of each estimation experiment held out for choosing
  int max_candidates = 700;        ///< candidate pool size for forward selection
  Focus focus = Focus::kPrediction;
  int max_iterations = 25;  ///< Levenberg-Marquardt iterations per stage (0: initialisation only)
  /// Simulation-error windows per stage (samples; 0: whole experiments);
  /// empty: DefaultWindowSchedule (refine.h).
  std::vector<int> windows;
  int patience = 10;        ///< early stopping: iterations without a better hold-out free run
  FrolsOptions polynomial;  ///< degree, criterion, max terms, forgetting (polynomial maps)
  /// Polynomial terms per output, when already chosen (e.g. by the structure
  /// search): only their coefficients are estimated. Empty: FROLS chooses.
  std::vector<std::vector<Monomial>> polynomial_terms;
  /// Saturate the model's output at the range of the estimation outputs (narx.h).
  bool output_limits = true;
  std::uint64_t seed = 1;
  int threads = 2;  ///< see the file comment
  const std::atomic<bool>* interrupt =
      nullptr;  ///< set (e.g. on Ctrl-C) to stop, keeping the best so far
  std::function<void(const FitProgress&)> progress;

  /// False, with the reason in *error, for settings no fit can use: negative
  /// iterations, a hold-out fraction outside (0, 1), a unit count outside
  /// -1 .. 2000, fewer than one unit, candidate, thread or patience step, a
  /// negative window, a polynomial degree outside 1 .. 5, no terms, or a
  /// forgetting factor outside (0, 1]. The output count is checked by the fit.
  bool IsValid(std::string* error) const;
};

struct FitSummary {
  std::vector<int> units;                ///< per output (polynomials: terms)
  std::vector<std::string> termination;  ///< per refined group
  std::vector<int> iterations;
  /// Per refined group: LM cost (focus prediction) or free-run squared error
  /// on the hold-out data, in scaled units (focus simulation), before / after.
  std::vector<double> initial_cost;
  std::vector<double> final_cost;
  /// What the divergence guard did, if anything (empty: the first model was bounded).
  std::vector<std::string> guard;
  bool interrupted = false;
  double fit_time_s = 0.0;
};

struct ArxOptions {
  bool intercept = true;      ///< MATLAB's arx has none
  bool output_limits = true;  ///< as NarxFitOptions::output_limits
};

/// ARX by least squares. Throws InputError for too few samples or a singular
/// (rank-deficient) regression.
NarxModel FitArx(const Dataset& estimation, const NarxOrders& orders,
                 const ArxOptions& options = {});

/// Checks a unit-count setting (NarxFitOptions::units) for `ny` outputs: one
/// count or one per output, each in 0 .. 2000 (-1: to be chosen). Throws
/// InputError naming `where`.
void CheckUnits(const std::vector<int>& units, int ny, const std::string& where = "units");

/// NARX with the chosen nonlinearity. Throws InputError as FitArx does, and
/// when no bounded model can be found.
NarxModel FitNarx(const Dataset& estimation, const NarxOrders& orders,
                  const NarxFitOptions& options, FitSummary* summary = nullptr);

struct UnitChoice {
  int units = 0;
  double holdout_fit_pct =
      0.0;  ///< mean free-run fit over outputs on the held-out tail (NaN: no bounded trial)
};

/// The unit count of a network NARX (focus simulation) chosen as FitNarx does
/// without given units: trial fits on the head of each estimation experiment,
/// scored by their free run on the held-out tail.
UnitChoice ChooseNetworkUnits(const Dataset& estimation, const NarxOrders& orders,
                              const NarxFitOptions& options);

/// Whether every output's free run over `data` stays inside the model's
/// envelope (or, without one, the envelope around `data`).
std::vector<bool> BoundedFreeRun(const NarxModel& model, const Dataset& data);

}  // namespace ugv
