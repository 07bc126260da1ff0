#pragma once
// Order selection when orders are not given (docs/identification.md, "Order and size selection"):
// every candidate (na, nb, nk uniform over channels, within the bounds, with
// the orders the user fixed kept) is fitted on the head of each estimation
// experiment and scored by the mean free-run FitPercent over outputs on the
// held-out tail of the same experiments. Validation data is never used.
// For NARX the candidates are scored with quick networks (few units, no
// refinement); the final model is then fitted with the full options.

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/narx/fit.h"
#include "ugv/sysid/narx/narx.h"

namespace ugv {

struct OrderSearch {
  std::optional<Eigen::MatrixXi> na, nb, nk;  ///< fixed when given
  int max_na = 3;
  int max_nb = 3;
  int max_nk = 1;
  double holdout_fraction = 0.25;
  int quick_units = 10;
  ArxOptions arx;  ///< options of ARX candidates
};

struct OrderScore {
  NarxOrders orders;
  double holdout_fit_pct = 0.0;  ///< mean over outputs, free run
};

/// Returns the best orders; `table` (if given) receives every candidate's score.
NarxOrders SelectOrders(const Dataset& estimation, ModelStructure structure,
                        const NarxFitOptions& options, const OrderSearch& search,
                        std::vector<OrderScore>* table = nullptr);

}  // namespace ugv
