#include "ugv/sysid/narx/order_selection.h"

#include <fmt/format.h>

#include <limits>

#include "ugv/core/error.h"
#include "ugv/sysid/metrics/metrics.h"

namespace ugv {

NarxOrders SelectOrders(const Dataset& est, ModelStructure structure, const NarxFitOptions& options,
                        const OrderSearch& search, std::vector<OrderScore>* table) {
  const auto [fit, hold] = est.SplitByFraction(1.0 - search.holdout_fraction);
  const int ny = est.ny(), nu = est.nu();
  auto values = [](const std::optional<Eigen::MatrixXi>& fixed, int lo, int hi) {
    std::vector<int> v;
    if (fixed) return std::vector<int>{-1};  // -1: use the fixed matrix
    for (int k = lo; k <= hi; ++k) v.push_back(k);
    return v;
  };
  NarxFitOptions quick = options;
  quick.units = {search.quick_units};
  quick.max_iterations = 0;
  quick.progress = nullptr;
  quick.focus = Focus::kPrediction;
  bool found = false;
  std::string last_error;
  OrderScore best;
  for (int na : values(search.na, 0, search.max_na))
    for (int nb : values(search.nb, 1, search.max_nb))
      for (int nk : values(search.nk, 0, search.max_nk)) {
        NarxOrders o =
            NarxOrders::Uniform(ny, nu, std::max(na, 0), std::max(nb, 0), std::max(nk, 0));
        if (search.na) o.na = *search.na;
        if (search.nb) o.nb = *search.nb;
        if (search.nk) o.nk = *search.nk;
        if (o.na.sum() + o.nb.sum() == 0) continue;
        double score = 0.0;
        try {
          const NarxModel m = structure == ModelStructure::kArx ? FitArx(fit, o, search.arx)
                                                                : FitNarx(fit, o, quick);
          const DatasetMetrics metrics = EvaluateModel(m, hold);
          for (const auto& out : metrics.outputs) {
            if (!out.stable_free_run) score = std::numeric_limits<double>::quiet_NaN();
            score += out.fit_simulation_pct / ny;
          }
        } catch (const InputError& e) {
          last_error = e.what();
          continue;  // too few samples or singular at this order: not a candidate
        }
        if (!std::isfinite(score)) continue;
        if (table) table->push_back({o, score});
        if (!found || score > best.holdout_fit_pct) {
          best = {o, score};
          found = true;
        }
        if (options.interrupt && options.interrupt->load()) break;
      }
  if (!found)
    throw InputError("order selection: no candidate order could be fitted on the estimation data" +
                     (last_error.empty() ? std::string(" (every candidate's free run diverged)")
                                         : " (last candidate: " + last_error + ")"));
  return best.orders;
}

}  // namespace ugv
