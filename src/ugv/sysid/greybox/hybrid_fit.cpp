#include "ugv/sysid/greybox/hybrid_fit.h"

#include <fmt/format.h>

#include <cmath>

#include "ugv/core/error.h"
#include "ugv/sysid/greybox/hybrid.h"

namespace ugv {
namespace {

/// Experiments shorter than this keep every sample in the head.
constexpr Eigen::Index kMinTailExperiment = 8;

/// The head of every experiment (all but its last `tail` fraction) and the
/// number of samples each keeps.
Dataset Head(const Dataset& data, double tail, std::vector<Eigen::Index>& kept) {
  Dataset head(data.sample_time_s(), data.inputs(), data.outputs());
  kept.clear();
  for (const Experiment& e : data.experiments()) {
    const Eigen::Index n = e.samples();
    const Eigen::Index cut =
        n < kMinTailExperiment ? n : n - static_cast<Eigen::Index>(std::round(tail * n));
    Experiment h = e;
    h.u = e.u.topRows(cut);
    h.y = e.y.topRows(cut);
    kept.push_back(cut);
    head.Add(std::move(h));
  }
  return head;
}

/// Standard deviation of every output over all experiments (1 for a constant one).
Eigen::VectorXd OutputSpread(const Dataset& d) {
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(d.ny()), sq = sum;
  double n = 0.0;
  for (const auto& e : d.experiments()) {
    sum += e.y.colwise().sum().transpose();
    sq += e.y.array().square().colwise().sum().matrix().transpose();
    n += static_cast<double>(e.samples());
  }
  Eigen::VectorXd s(d.ny());
  for (int i = 0; i < d.ny(); ++i) {
    const double mean = sum[i] / n, var = std::max(0.0, sq[i] / n - mean * mean);
    s[i] = var > 0.0 ? std::sqrt(var) : 1.0;
  }
  return s;
}

/// Weighted RMSE of the free runs of `m` over the tails (samples from
/// kept[k] on), each run over its whole experiment from its fit start state.
double TailRmse(const GreyboxModel& m, const Dataset& data, const std::vector<Eigen::Index>& kept) {
  const Eigen::VectorXd s = OutputSpread(data);
  double sum = 0.0, n = 0.0;
  for (std::size_t k = 0; k < data.experiments().size(); ++k) {
    const Experiment& e = data.experiments()[k];
    if (kept[k] >= e.samples()) continue;
    const Eigen::MatrixXd run = m.Simulate(e.u, m.FitStartState(e));
    for (Eigen::Index t = kept[k]; t < e.samples(); ++t)
      for (int j = 0; j < m.ny(); ++j) {
        const double r = (run(t, j) - e.y(t, j)) / s[j];
        sum += r * r;
        n += 1.0;
      }
  }
  const double rmse = std::sqrt(sum / n);
  return std::isfinite(rmse) ? rmse : std::numeric_limits<double>::infinity();
}

/// The grey box alone (unless given), and the network's scales from its free run.
void PrepareStart(GreyboxModel& m, const Dataset& data, const HybridFitOptions& o, int starts,
                  GreyboxFitSummary* summary) {
  if (o.network_given) return;
  if (starts > 0) {
    GreyboxModel grey = HybridBaseModel(m);
    GreyboxFitOptions fit = o.fit;
    fit.starts = starts;
    const GreyboxFitSummary s = FitGreybox(grey, data, fit);
    if (summary) *summary = s;
    for (std::size_t k = 0; k < grey.parameters().size(); ++k)
      m.mutable_parameters()[k].value = grey.parameters()[k].value;
    m.mutable_estimate() = grey.estimate();
  }
  SetHybridScales(m, data);
}

/// The seed of the network's draw k (0: the model's own, drawn from the seed).
std::uint64_t DrawSeed(std::uint64_t seed, int k) {
  return seed + static_cast<std::uint64_t>(k) * 0x9E3779B97F4A7C15ULL;
}

/// The joint fit from `start` with prior sigma_w and grey-box residual variance
/// `variance`, from each of `draws` draws of the network (the first: the start's
/// own); the lowest cost wins. The fitted model replaces `start`.
GreyboxFitSummary JointFit(GreyboxModel& start, const Dataset& data, const HybridFitOptions& o,
                           double prior, double variance, int draws, double* penalty) {
  GreyboxFitOptions fit = o.fit;
  fit.starts = 1;
  *penalty = variance / (prior * prior);
  fit.penalty = HybridPenalty(start, *penalty);
  GreyboxModel best;
  GreyboxFitSummary best_summary;
  for (int k = 0; k < draws; ++k) {
    GreyboxModel m = start;
    if (k > 0) InitialiseHybridWeights(m, DrawSeed(o.fit.seed, k));
    const GreyboxFitSummary s = FitGreybox(m, data, fit);
    if (k == 0 || s.lm.final_cost < best_summary.lm.final_cost) {
      best = std::move(m);
      best_summary = s;
    }
    if (o.fit.lm.interrupt && o.fit.lm.interrupt->load()) break;
  }
  start = std::move(best);
  return best_summary;
}

/// The network off: its output weights zero and every weight fixed.
void NetworkOff(GreyboxModel& m) {
  for (GreyboxParameter& p : m.mutable_parameters())
    if (IsResidualWeight(p.name)) {
      p.fixed = true;
      if (p.name.rfind("residual_w2_", 0) == 0) p.value = 0.0;
    }
}

/// The check on the tails, from `start` (the grey box fitted on the whole
/// data, refitted on the heads from there, one start): whether the hybrid
/// from any draw (a saved network: once, from it), fitted on the heads,
/// predicts the tails better than the heads' grey box.
bool CheckOnTail(const GreyboxModel& start, const Dataset& data, const HybridFitOptions& o,
                 HybridFitSummary& out) {
  std::vector<Eigen::Index> kept;
  const Dataset head = Head(data, o.tail, kept);
  for (std::size_t k = 0; k < kept.size(); ++k) {
    out.head_samples += static_cast<int>(kept[k]);
    out.tail_samples += static_cast<int>(data.experiments()[k].samples() - kept[k]);
  }
  if (out.tail_samples == 0)
    throw InputError(fmt::format(
        "grey-box {}: no estimation experiment has {} samples or more to hold out a tail for "
        "the check of the residual network",
        start.structure().name(), kMinTailExperiment));
  GreyboxModel head_start = start;
  PrepareStart(head_start, head, o, 1, nullptr);
  GreyboxModel grey = head_start;
  NetworkOff(grey);
  out.tail_rmse_greybox = TailRmse(grey, data, kept);
  const double variance = GreyboxResidualVariance(head_start, head);
  bool better = false;
  for (int k = 0; k < out.draws; ++k) {
    GreyboxModel m = head_start;
    if (k > 0) InitialiseHybridWeights(m, DrawSeed(o.fit.seed, k));
    double penalty = 0.0;
    JointFit(m, head, o, o.prior, variance, 1, &penalty);
    out.tail_rmse_hybrid.push_back(TailRmse(m, data, kept));
    better = better || out.tail_rmse_hybrid.back() < out.tail_rmse_greybox;
    if (o.fit.lm.interrupt && o.fit.lm.interrupt->load()) break;
  }
  return better;
}

}  // namespace

HybridFitSummary FitHybrid(GreyboxModel& model, const Dataset& data,
                           const HybridFitOptions& options) {
  if (HybridUnits(model.structure()) == 0)
    throw InputError(
        fmt::format("grey-box {}: not a hybrid (no residual network)", model.structure().name()));
  if (!(options.prior > 0.0))
    throw InputError(fmt::format("grey-box {}: the network's prior must be > 0 (got {})",
                                 model.structure().name(), options.prior));
  HybridFitSummary out;
  out.prior = options.prior;
  out.draws = options.network_given ? 1 : std::max(1, options.draws);
  const int starts = options.fit_greybox ? options.fit.starts : 0;
  PrepareStart(model, data, options, starts, &out.greybox);
  out.greybox_fitted = starts > 0 && !options.network_given;
  out.network = !(options.tail > 0.0) || CheckOnTail(model, data, options, out);
  if (!out.network) {
    // The grey box predicted the tail best: the network off, the grey box's
    // values kept (no iteration: the estimate at them).
    NetworkOff(model);
    GreyboxFitOptions fit = options.fit;
    fit.starts = 1;
    fit.lm.max_iterations = 0;
    out.joint = FitGreybox(model, data, fit);
    return out;
  }
  out.joint = JointFit(model, data, options, out.prior, GreyboxResidualVariance(model, data),
                       out.draws, &out.penalty);
  return out;
}

}  // namespace ugv
