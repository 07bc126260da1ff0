#pragma once
// Fitting a neural state-space model (ss_net.h) by the truncated simulation
// loss (docs/identification.md, "Neural state space"), as SUBNET: from every
// sample k of the estimation data a subsequence starts; the encoder reads the
// `window` samples before k and the model runs T steps on the inputs alone;
// the loss is the mean squared normalised output error over all T steps of a
// mini-batch of subsequences. Gradients are exact (reverse mode through the
// T steps, the integrator's stages and the encoder), steps by Adam. The last
// `holdout` fraction of every estimation experiment is kept out and scored by
// its whole free run after every epoch; the best epoch is kept (early
// stopping), and the step size halves after every quarter of `patience`
// epochs without a better score. Several starts from different initial
// weights are trained (in parallel on `threads`) and the best held-out score
// wins. Seeded: the same seed gives the same model for any thread count.

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/ss/ss_model.h"

namespace ugv {

struct SsFitOptions {
  SsShape shape;    ///< nx, units, window, time, step, priors (nu, ny from the data)
  int horizon = 0;  ///< T, samples; 0: chosen (SsDefaultHorizon)
  int batch = 64;   ///< subsequences per step
  /// An epoch: this many batches of subsequences drawn at random without
  /// replacement (all of them when fewer), then the held-out score.
  int batches_per_epoch = 20;
  int max_epochs = 300;
  int patience = 40;  ///< epochs without a better held-out score before stopping
  double learning_rate = 0.01;
  double holdout = 0.2;    ///< fraction of every experiment kept for early stopping
  std::uint64_t seed = 1;  ///< initial weights and the order of the subsequences
  /// Trainings from different initial weights (seed, seed + 1, ...); the one
  /// with the best held-out score is kept.
  int starts = 3;
  int threads = 1;  ///< starts trained at once
  const std::atomic<bool>* interrupt = nullptr;
  std::function<void(int epoch, double train_loss, double holdout_nrmse)> progress;

  /// False, with the reason, for options no fit can use.
  bool IsValid(std::string* why) const;
};

struct SsFitSummary {
  int epochs = 0;            ///< run
  int best_epoch = 0;        ///< kept (0: the initial weights)
  double train_loss = 0;     ///< of the last epoch, normalised units
  double holdout_nrmse = 0;  ///< mean over outputs of the kept epoch (NaN: no held-out data)
  int horizon = 0;
  long long subsequences = 0;
  std::string stop;  ///< "patience", "max epochs", "interrupted", "no held-out data"
  bool interrupted = false;
  double score = 0;    ///< what chose between starts: held-out NRMSE, else training loss
  int best_start = 1;  ///< 1-based
  std::vector<double> start_scores;
};

/// T for `training_samples` per experiment (the shortest experiment's
/// training part): a tenth of it, within [10, 100], never past its end.
int SsDefaultHorizon(Eigen::Index shortest_training_samples, int window);

/// Fits a model to `data` (nu, ny and the sample time taken from it). Throws
/// InputError for invalid options or data too short for the window.
SsModel FitSsModel(const Dataset& data, const SsFitOptions& options, SsFitSummary* summary);

}  // namespace ugv
