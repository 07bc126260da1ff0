#include "ugv/sysid/auto_select.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <limits>

#include "ugv/core/error.h"
#include "ugv/sysid/metrics/metrics.h"
#include "ugv/sysid/polynomial/polynomial_search.h"

namespace ugv {

std::vector<CandidateFamily> DefaultFamilies(const NarxFitOptions& base) {
  std::vector<CandidateFamily> f;
  f.push_back({"arx", ModelStructure::kArx, base});
  CandidateFamily poly{"polynomial", ModelStructure::kNarx, base};
  poly.fit.nonlinearity = NonlinearityType::kPolynomial;
  poly.fit.focus = Focus::kSimulation;
  f.push_back(poly);
  for (NonlinearityType t : {NonlinearityType::kSigmoidnet, NonlinearityType::kWavenet}) {
    CandidateFamily net{ToString(t), ModelStructure::kNarx, base};
    net.fit.nonlinearity = t;
    net.fit.focus = Focus::kSimulation;
    net.fit.units.clear();
    f.push_back(net);
  }
  return f;
}

FamilyChoice ChooseFamilyStructure(const Dataset& data, const CandidateFamily& family,
                                   const OrderSearch& search) {
  FamilyChoice c;
  c.family = family;
  const int ny = data.ny();
  if (family.structure == ModelStructure::kNarx &&
      family.fit.nonlinearity == NonlinearityType::kPolynomial) {
    PolynomialSearch ps;
    ps.holdout_fraction = search.holdout_fraction;
    const PolynomialChoice p = ChoosePolynomial(data, family.fit, search, ps);
    c.orders = p.orders;
    c.family.fit = PolynomialFitOptions(family.fit, p);
    c.holdout_fit_pct = p.holdout_fit_pct;
    c.polynomial = p;
    c.description =
        fmt::format("polynomial degree {}, {} terms, {}, na={} nb={} nk={}", p.degree, p.terms,
                    p.simulation ? "simulation error"
                                 : fmt::format("least squares (forgetting {})", p.forgetting),
                    FormatOrderMatrix(p.orders.na), FormatOrderMatrix(p.orders.nb),
                    FormatOrderMatrix(p.orders.nk));
    return c;
  }
  std::vector<OrderScore> table;
  c.orders = search.na && search.nb && search.nk
                 ? NarxOrders{*search.na, *search.nb, *search.nk}
                 : SelectOrders(data, family.structure, family.fit, search, &table);
  const std::string orders =
      fmt::format("na={} nb={} nk={}", FormatOrderMatrix(c.orders.na),
                  FormatOrderMatrix(c.orders.nb), FormatOrderMatrix(c.orders.nk));
  if (family.structure == ModelStructure::kArx) {
    const auto [head, tail] = data.SplitByFraction(1.0 - search.holdout_fraction);
    for (const auto& o : EvaluateModel(FitArx(head, c.orders, search.arx), tail).outputs)
      c.holdout_fit_pct += o.fit_simulation_pct / ny;
    c.description = "arx " + orders;
    return c;
  }
  NarxFitOptions fit = family.fit;
  fit.holdout_fraction = search.holdout_fraction;
  const UnitChoice u = ChooseNetworkUnits(data, c.orders, fit);
  c.family.fit.units = {u.units};
  c.holdout_fit_pct = u.holdout_fit_pct;
  c.description = fmt::format("{} {} units, {}", family.name, u.units, orders);
  return c;
}

NarxModel FitChosen(const Dataset& data, const FamilyChoice& c, const OrderSearch& search,
                    FitSummary* summary) {
  if (c.family.structure == ModelStructure::kArx) {
    if (summary) *summary = {};
    return FitArx(data, c.orders, search.arx);
  }
  if (c.polynomial) return FitPolynomialChoice(data, *c.polynomial, c.family.fit, summary);
  return FitNarx(data, c.orders, c.family.fit, summary);
}

std::vector<FamilyChoice> ChooseFamilyStructures(const Dataset& est,
                                                 const std::vector<CandidateFamily>& families,
                                                 const OrderSearch& s,
                                                 std::vector<FamilyScore>* table, int* best) {
  std::vector<FamilyScore>& t = *table;
  *best = -1;
  double best_score = -std::numeric_limits<double>::infinity();
  std::vector<FamilyChoice> choices;
  for (const CandidateFamily& family : families) {
    if (family.fit.progress)
      family.fit.progress({"auto " + family.name, 0, static_cast<int>(t.size()) + 1, 0.0});
    FamilyScore score;
    score.family = family.name;
    score.holdout_fit_pct = std::numeric_limits<double>::quiet_NaN();
    const auto start = std::chrono::steady_clock::now();
    try {
      FamilyChoice c = ChooseFamilyStructure(est, family, s);
      score.description = c.description;
      if (std::isfinite(c.holdout_fit_pct)) {
        score.holdout_fit_pct = c.holdout_fit_pct;
        if (c.holdout_fit_pct > best_score) {
          best_score = c.holdout_fit_pct;
          *best = static_cast<int>(choices.size());
        }
      } else {
        score.error = "free run diverged on the hold-out data";
      }
      choices.push_back(std::move(c));
    } catch (const InputError& e) {
      score.error = e.what();
      choices.emplace_back();
    }
    score.fit_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    t.push_back(score);
    const auto* interrupt = family.fit.interrupt;
    if (interrupt && interrupt->load()) break;
  }
  return choices;
}

AutoResult IdentifyAuto(const Dataset& est, const std::vector<CandidateFamily>& families,
                        const OrderSearch& search, double holdout_fraction) {
  OrderSearch s = search;
  s.holdout_fraction = holdout_fraction;
  AutoResult r;
  int best = -1;
  const std::vector<FamilyChoice> choices =
      ChooseFamilyStructures(est, families, s, &r.table, &best);
  if (best < 0) {
    std::string why;
    for (const auto& row : r.table) why += fmt::format("; {}: {}", row.family, row.error);
    throw InputError(fmt::format(
        "automatic model choice: no model family gave a bounded free run on the held-out "
        "estimation data{}",
        why));
  }
  FamilyChoice winner = choices[static_cast<std::size_t>(best)];
  r.family = winner.family.name;
  // Interrupted during the search: the search ends there, and the best
  // structure so far is still fitted in full (a fit stopped at once would
  // keep a one-term polynomial or an unrefined network).
  const auto* interrupt = winner.family.fit.interrupt;
  if (interrupt && interrupt->load()) winner.family.fit.interrupt = nullptr;
  r.fit = winner.family.fit;
  r.model = FitChosen(est, winner, s, &r.summary);
  r.fit.interrupt = interrupt;
  return r;
}

}  // namespace ugv
