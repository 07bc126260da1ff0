#pragma once
// Automatic model choice (`ugv identify` without structure flags). Every
// family -- ARX, polynomial NARX (FROLS), sigmoid-network and wavelet-network
// NARX -- makes its own structure choices (orders; degree, terms and
// forgetting; units) the way it does alone: candidates fitted on the head of
// each estimation experiment, scored by their free run on the held-out tail
// (the same split for every family). A family's score is that of its best
// candidate (mean FitPercent over outputs; a free run that leaves the output
// envelope does not count). The best family's structure is then fitted on
// the estimation data. Validation data is never used.

#include <optional>
#include <string>
#include <vector>

#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/narx/fit.h"
#include "ugv/sysid/narx/narx.h"
#include "ugv/sysid/narx/order_selection.h"
#include "ugv/sysid/polynomial/polynomial_search.h"

namespace ugv {

/// One family's procedure: orders searched within `search`, then the fit.
struct CandidateFamily {
  std::string name;  ///< "arx", "polynomial", "sigmoidnet", "wavenet"
  ModelStructure structure = ModelStructure::kNarx;
  NarxFitOptions fit;  ///< nonlinearity, focus, degree, ...
};

/// The families tried by default, with `base` supplying seed, threads,
/// iterations, interrupt and progress.
std::vector<CandidateFamily> DefaultFamilies(const NarxFitOptions& base);

struct FamilyScore {
  std::string family;
  std::string description;       ///< the structure chosen (orders, units, terms)
  double holdout_fit_pct = 0.0;  ///< mean over outputs; NaN when it diverged or failed
  double fit_time_s = 0.0;       ///< of the family's structure search
  std::string error;             ///< why the family gave no model (empty: it did)
};

struct AutoResult {
  NarxModel model;  ///< the winner fitted on all estimation data
  std::string family;
  NarxFitOptions fit;  ///< the winner's options (nonlinearity, focus, degree, ...)
  FitSummary summary;
  std::vector<FamilyScore> table;
};

/// A family's structure choice on `data` and its hold-out score.
struct FamilyChoice {
  CandidateFamily family;  ///< with the choices fixed (units, degree, terms, ...)
  NarxOrders orders;
  double holdout_fit_pct = 0.0;
  std::string description;
  std::optional<PolynomialChoice> polynomial;  ///< the polynomial search's choice
};
FamilyChoice ChooseFamilyStructure(const Dataset& data, const CandidateFamily& family,
                                   const OrderSearch& search);

/// Fits a chosen structure on `data`.
NarxModel FitChosen(const Dataset& data, const FamilyChoice& choice, const OrderSearch& search,
                    FitSummary* summary = nullptr);

/// Every family's structure choice (one entry per family tried, in order; a
/// family that failed has an empty description and its row in *table says
/// why), and in *best the index of the best hold-out score (-1: none).
std::vector<FamilyChoice> ChooseFamilyStructures(const Dataset& estimation,
                                                 const std::vector<CandidateFamily>& families,
                                                 const OrderSearch& search,
                                                 std::vector<FamilyScore>* table, int* best);

/// Throws InputError when no family gives a bounded model.
AutoResult IdentifyAuto(const Dataset& estimation, const std::vector<CandidateFamily>& families,
                        const OrderSearch& search, double holdout_fraction = 0.25);

}  // namespace ugv
