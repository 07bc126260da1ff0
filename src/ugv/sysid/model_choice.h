#pragma once
// Choosing between fitted structures of different families by how they
// generalise (docs/identification.md, "The automatic choice"): every
// candidate is refitted on several splits of the estimation data and scored
// by its free run on the held-out block of each,
//
//   blocks: whole experiments when the data has several (up to `count`
//           groups of them), else `count` contiguous folds of the record;
//   score:  the mean over blocks of the mean free-run fit % over outputs;
//   spread: the standard deviation of the block scores;
//   ratio:  held-out over fitted-data free-run RMSE, the worst output, the
//           median over blocks.
//
// A candidate whose free run diverges on a block (or whose fit fails) is
// refused. Of the others, the one with the best score is the reference; the
// others are compared with it block by block (the same splits, so what makes
// one block harder for every model cancels): the gap is the mean of the
// reference's block score minus the candidate's, with its standard error.
// The candidate with the fewest parameters among those whose gap is at most
// 2 standard errors (with 2 or 3 blocks a smaller gap is no evidence of a
// difference) and at most the reference's own spread over the blocks (two
// blocks give a poor standard error: a candidate much worse on one of them is
// not alike) is chosen; a single block has neither, so only an equal score
// counts. A candidate that fits only its own excitation scores low on the
// held-out blocks however well its own structure search scored it; the
// ratio is reported, and noted when the chosen one's exceeds
// kGeneralisationWarnRatio.

#include <atomic>
#include <functional>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/identified_model.h"

namespace ugv {

/// One candidate: a family with its structure fixed, and how to fit it.
struct ModelCandidate {
  std::string family;       ///< "arx", "polynomial", ..., "ss"
  std::string description;  ///< the structure
  /// The family's own structure search's hold-out score (reports; NaN: none).
  double search_fit_pct = std::numeric_limits<double>::quiet_NaN();
  std::function<std::unique_ptr<IdentifiedModel>(const Dataset&)> fit;
};

/// The data a candidate is fitted on and the block it is scored on, per split.
struct HeldOutBlocks {
  std::string kind;  ///< "experiments", "contiguous folds" or "tail" (a single head/tail split)
  std::vector<Dataset> fit, held;
  std::vector<std::string> names;  ///< per block, for reports ("e1,e4", "fold 2 of 3")
};

/// Up to `count` blocks (>= 2 unless the data is too short, then one
/// head/tail split at 1 - `tail_fraction`); folds shorter than `min_samples`
/// are not made.
HeldOutBlocks MakeHeldOutBlocks(const Dataset& estimation, int count, Eigen::Index min_samples,
                                double tail_fraction = 0.25);

struct CandidateScore {
  std::string family, description;
  double search_fit_pct = std::numeric_limits<double>::quiet_NaN();  ///< ModelCandidate's
  int parameters = 0;                ///< of the model fitted on the first split
  std::vector<double> block_fit;     ///< per block; NaN: diverged or failed
  double score = 0.0, spread = 0.0;  ///< NaN when any block is NaN
  double ratio = 0.0;                ///< see the top of the file
  /// The reference's block scores minus this one's: mean and standard error
  /// (NaN when refused).
  double gap = std::numeric_limits<double>::quiet_NaN();
  double gap_se = std::numeric_limits<double>::quiet_NaN();
  std::string refused;  ///< why it was not eligible (empty: it was)
  double fit_time_s = 0.0;
};

struct ModelChoiceResult {
  std::vector<CandidateScore> rows;
  int chosen = -1;     ///< index into rows
  int reference = -1;  ///< the best score
  std::string blocks_kind;
  std::vector<std::string> block_names;
  std::string note;  ///< e.g. "every candidate exceeded the ratio: the ratio was not applied"
};

/// Scores every candidate on `blocks` and chooses (see above). Throws
/// InputError when no candidate has a bounded free run on every block.
/// `interrupt` stops after the candidate under way (the rest are left out).
ModelChoiceResult ChooseModel(const std::vector<ModelCandidate>& candidates,
                              const HeldOutBlocks& blocks,
                              const std::atomic<bool>* interrupt = nullptr,
                              const std::function<void(const std::string&)>& status = {});

/// {"blocks": kind, "block_names": [...], "note", "candidates": [{family,
/// structure, search_fit_pct, parameters, block_fit_pct: [...], score,
/// spread, ratio, refused, chosen, reference[, fit_time_s]}]} (without the
/// times when `timings` is false: the model file's copy).
nlohmann::json ModelChoiceJson(const ModelChoiceResult& r, bool timings = true);
/// The same as a table for terminals.
std::string FormatModelChoice(const ModelChoiceResult& r);

}  // namespace ugv
