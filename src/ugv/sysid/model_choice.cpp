#include "ugv/sysid/model_choice.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "ugv/core/error.h"
#include "ugv/sysid/metrics/metrics.h"

namespace ugv {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Dataset EmptyLike(const Dataset& d) { return Dataset(d.sample_time_s(), d.inputs(), d.outputs()); }

HeldOutBlocks ExperimentBlocks(const Dataset& est, int count) {
  HeldOutBlocks b;
  b.kind = "experiments";
  const int n = static_cast<int>(est.experiments().size()), k = std::min(count, n);
  for (int g = 0; g < k; ++g) {
    Dataset fit = EmptyLike(est), held = EmptyLike(est);
    std::string names;
    for (int i = 0; i < n; ++i) {
      const Experiment& e = est.experiments()[static_cast<std::size_t>(i)];
      if (i % k == g) {
        held.Add(e);
        if (!names.empty()) names += ',';
        names += e.name;
      } else {
        fit.Add(e);
      }
    }
    b.fit.push_back(std::move(fit)), b.held.push_back(std::move(held)), b.names.push_back(names);
  }
  return b;
}

/// Contiguous folds of every experiment at once: fold g is the g-th k-th of
/// each; the rest of each experiment, before and after, are fitted on.
HeldOutBlocks FoldBlocks(const Dataset& est, int k) {
  HeldOutBlocks b;
  b.kind = "contiguous folds";
  for (int g = 0; g < k; ++g) {
    Dataset fit = EmptyLike(est), held = EmptyLike(est);
    for (const Experiment& e : est.experiments()) {
      const Eigen::Index n = e.samples(), lo = n * g / k, hi = n * (g + 1) / k;
      auto piece = [&](Eigen::Index from, Eigen::Index to, const std::string& suffix) {
        return Experiment{e.name + suffix, e.u.middleRows(from, to - from),
                          e.y.middleRows(from, to - from), e.start_time_s, e.kind};
      };
      held.Add(piece(lo, hi, ""));
      if (lo > 0) fit.Add(piece(0, lo, " (before)"));
      if (hi < n) fit.Add(piece(hi, n, " (after)"));
    }
    b.fit.push_back(std::move(fit)), b.held.push_back(std::move(held));
    b.names.push_back(fmt::format("fold {} of {}", g + 1, k));
  }
  return b;
}

}  // namespace

HeldOutBlocks MakeHeldOutBlocks(const Dataset& est, int count, Eigen::Index min_samples,
                                double tail_fraction) {
  if (est.experiments().size() >= 2 && count >= 2) return ExperimentBlocks(est, count);
  Eigen::Index shortest = std::numeric_limits<Eigen::Index>::max();
  for (const Experiment& e : est.experiments()) shortest = std::min(shortest, e.samples());
  int k = count;
  while (k >= 2 && shortest / k < min_samples) --k;
  if (k >= 2) return FoldBlocks(est, k);
  HeldOutBlocks b;
  b.kind = "tail";
  auto [head, tail] = est.SplitByFraction(1.0 - tail_fraction);
  b.fit.push_back(std::move(head)), b.held.push_back(std::move(tail));
  b.names.push_back(fmt::format("last {:.0f} %", 100.0 * tail_fraction));
  return b;
}

namespace {

/// Mean free-run fit over outputs (NaN when any output's run left its envelope),
/// and the worst held-out / fitted free-run RMSE ratio.
std::pair<double, double> ScoreBlock(const IdentifiedModel& m, const Dataset& fit,
                                     const Dataset& held) {
  const DatasetMetrics h = m.Evaluate(held), f = m.Evaluate(fit);
  double score = 0.0, ratio = 0.0;
  for (std::size_t j = 0; j < h.outputs.size(); ++j) {
    const OutputMetrics& o = h.outputs[j];
    if (!o.stable_free_run || !std::isfinite(o.fit_simulation_pct)) return {kNaN, kNaN};
    score += o.fit_simulation_pct / static_cast<double>(h.outputs.size());
    const double r = f.outputs[j].rmse_simulation > 0.0
                         ? o.rmse_simulation / f.outputs[j].rmse_simulation
                         : std::numeric_limits<double>::infinity();
    ratio = std::max(ratio, r);
  }
  return {score, ratio};
}

CandidateScore Score(const ModelCandidate& c, const HeldOutBlocks& b) {
  CandidateScore s;
  s.family = c.family, s.description = c.description, s.search_fit_pct = c.search_fit_pct;
  const auto start = std::chrono::steady_clock::now();
  std::vector<double> ratios;
  for (std::size_t k = 0; k < b.fit.size(); ++k) {
    double fit = kNaN;
    try {
      const std::unique_ptr<IdentifiedModel> m = c.fit(b.fit[k]);
      if (k == 0) s.parameters = m->num_parameters();
      const auto [score, ratio] = ScoreBlock(*m, b.fit[k], b.held[k]);
      fit = score;
      if (std::isfinite(score)) ratios.push_back(ratio);
    } catch (const InputError& e) {
      if (s.refused.empty()) s.refused = e.what();
    }
    s.block_fit.push_back(fit);
  }
  double sum = 0.0, sum2 = 0.0;
  for (double v : s.block_fit) sum += v, sum2 += v * v;
  const double n = static_cast<double>(s.block_fit.size());
  s.score = sum / n;
  s.spread = n > 1 ? std::sqrt(std::max(0.0, (sum2 - sum * sum / n) / (n - 1))) : 0.0;
  if (!std::isfinite(s.score)) s.spread = kNaN;
  s.ratio = Median(ratios);
  if (s.refused.empty() && !std::isfinite(s.score))
    s.refused = "free run diverged on a held-out block";
  s.fit_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

}  // namespace

namespace {

/// How many standard errors of the paired block differences a candidate may
/// trail the reference by and still count as scoring alike.
constexpr double kGapStandardErrors = 2.0;

/// The reference's score minus the candidate's, block by block: their mean
/// and its standard error (0 for a single block, or the reference itself).
void Gap(const CandidateScore& ref, CandidateScore& s) {
  const std::size_t k = s.block_fit.size();
  double sum = 0.0, sum2 = 0.0;
  for (std::size_t b = 0; b < k; ++b) {
    const double d = ref.block_fit[b] - s.block_fit[b];
    sum += d, sum2 += d * d;
  }
  const double n = static_cast<double>(k);
  s.gap = sum / n;
  s.gap_se = k > 1 ? std::sqrt(std::max(0.0, (sum2 - sum * sum / n) / (n - 1)) / n) : 0.0;
}

}  // namespace

ModelChoiceResult ChooseModel(const std::vector<ModelCandidate>& candidates,
                              const HeldOutBlocks& blocks, const std::atomic<bool>* interrupt,
                              const std::function<void(const std::string&)>& status) {
  ModelChoiceResult r;
  r.blocks_kind = blocks.kind, r.block_names = blocks.names;
  for (const ModelCandidate& c : candidates) {
    if (interrupt && interrupt->load()) break;
    if (status)
      status(fmt::format("scoring {} on {} held-out blocks", c.family, blocks.fit.size()));
    r.rows.push_back(Score(c, blocks));
  }
  auto bounded = [](const CandidateScore& s) { return std::isfinite(s.score); };
  const bool any = std::any_of(r.rows.begin(), r.rows.end(), bounded);
  if (!any) {
    std::string why;
    for (const auto& row : r.rows) why += fmt::format("; {}: {}", row.family, row.refused);
    throw InputError(
        "automatic model choice: no candidate gave a bounded free run on every "
        "held-out block" +
        why);
  }
  for (std::size_t i = 0; i < r.rows.size(); ++i)
    if (r.rows[i].refused.empty() &&
        (r.reference < 0 || r.rows[i].score > r.rows[static_cast<std::size_t>(r.reference)].score))
      r.reference = static_cast<int>(i);
  const CandidateScore ref = r.rows[static_cast<std::size_t>(r.reference)];
  for (CandidateScore& s : r.rows)
    if (s.refused.empty()) Gap(ref, s);
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const CandidateScore& s = r.rows[i];
    if (!s.refused.empty() || !(s.gap <= std::min(kGapStandardErrors * s.gap_se, ref.spread)))
      continue;
    const CandidateScore* c = r.chosen < 0 ? nullptr : &r.rows[static_cast<std::size_t>(r.chosen)];
    if (!c || s.parameters < c->parameters || (s.parameters == c->parameters && s.score > c->score))
      r.chosen = static_cast<int>(i);
  }
  const CandidateScore& chosen = r.rows[static_cast<std::size_t>(r.chosen)];
  if (chosen.ratio > kGeneralisationWarnRatio)
    r.note = fmt::format(
        "the chosen {} runs {:.2f} times worse on held-out blocks than on its fitted data (above "
        "{:g}): expect the same on unseen inputs",
        chosen.family, chosen.ratio, kGeneralisationWarnRatio);
  return r;
}

namespace {

nlohmann::json Finite(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

}  // namespace

nlohmann::json ModelChoiceJson(const ModelChoiceResult& r, bool timings) {
  nlohmann::json rows = nlohmann::json::array();
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const CandidateScore& s = r.rows[i];
    nlohmann::json blocks = nlohmann::json::array();
    for (double v : s.block_fit) blocks.push_back(Finite(v));
    rows.push_back({{"family", s.family},
                    {"structure", s.description},
                    {"search_fit_pct", Finite(s.search_fit_pct)},
                    {"parameters", s.parameters},
                    {"block_fit_pct", blocks},
                    {"score", Finite(s.score)},
                    {"spread", Finite(s.spread)},
                    {"gap", Finite(s.gap)},
                    {"gap_se", Finite(s.gap_se)},
                    {"ratio", Finite(s.ratio)},
                    {"refused", s.refused},
                    {"chosen", static_cast<int>(i) == r.chosen},
                    {"reference", static_cast<int>(i) == r.reference}});
    if (timings) rows.back()["fit_time_s"] = s.fit_time_s;
  }
  return {{"blocks", r.blocks_kind},
          {"block_names", r.block_names},
          {"note", r.note},
          {"candidates", rows}};
}

std::string FormatModelChoice(const ModelChoiceResult& r) {
  std::string names;
  for (const auto& n : r.block_names) {
    if (!names.empty()) names += "; ";
    names += n;
  }
  std::string s = fmt::format(
      "automatic model choice: free runs on held-out blocks of the estimation data ({}: {}); the "
      "fewest parameters among those whose gap to the best is within 2 standard errors and its "
      "spread\n",
      r.blocks_kind, names);
  s += fmt::format("  {:<11} {:>8} {:>22} {:>15} {:>15} {:>6} {:>7}  {}\n", "family", "search %",
                   "blocks %", "mean +- spread", "gap +- se", "ratio", "params", "structure");
  auto pct = [](double v) {
    return std::isfinite(v) ? fmt::format("{:.1f}", v) : std::string("-");
  };
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const CandidateScore& c = r.rows[i];
    std::string blocks;
    for (double v : c.block_fit) {
      if (!blocks.empty()) blocks += ' ';
      blocks += pct(v);
    }
    const std::string mean =
        std::isfinite(c.score) ? fmt::format("{:.2f} +- {:.2f}", c.score, c.spread) : "-";
    const std::string tag = static_cast<int>(i) == r.chosen      ? "   <- chosen"
                            : static_cast<int>(i) == r.reference ? "   (best score)"
                                                                 : "";
    const std::string gap =
        std::isfinite(c.gap) ? fmt::format("{:.2f} +- {:.2f}", c.gap, c.gap_se) : "-";
    s += fmt::format("  {:<11} {:>8} {:>22} {:>15} {:>15} {:>6} {:>7}  {}{}\n", c.family,
                     pct(c.search_fit_pct), blocks, mean, gap,
                     std::isfinite(c.ratio) ? fmt::format("{:.2f}", c.ratio) : "-", c.parameters,
                     c.refused.empty() ? c.description : c.description + " [" + c.refused + "]",
                     tag);
  }
  if (!r.note.empty()) s += "  " + r.note + "\n";
  return s;
}

}  // namespace ugv
