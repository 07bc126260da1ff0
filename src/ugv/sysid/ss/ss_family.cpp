#include "ugv/sysid/ss/ss_family.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "ugv/core/error.h"
#include "ugv/core/text.h"
#include "ugv/sysid/model_file.h"
#include "ugv/sysid/ss/ss_fit.h"

namespace ugv {

// ---- the model

std::unique_ptr<IdentifiedModel> SsIdentified::Clone() const {
  return std::make_unique<SsIdentified>(model_);
}

std::vector<Eigen::MatrixXd> SsIdentified::FreeRuns(const Dataset& data) const {
  if (data.ny() != static_cast<int>(model_.outputs().size()) ||
      data.nu() != static_cast<int>(model_.inputs().size()))
    throw InputError(fmt::format("the model has {} inputs and {} outputs, the data {} and {}",
                                 model_.inputs().size(), model_.outputs().size(), data.nu(),
                                 data.ny()));
  std::vector<Eigen::MatrixXd> runs;
  for (const Experiment& e : data.experiments()) runs.push_back(model_.Simulate(e));
  return runs;
}

ModelRuns SsIdentified::Run(const Experiment& x) const {
  const Eigen::MatrixXd sim = model_.Simulate(x);
  return {sim, sim};
}

DatasetMetrics SsIdentified::Evaluate(const Dataset& data, EvaluationStart) const {
  const std::vector<Eigen::MatrixXd> runs = FreeRuns(data);
  return ScoreRuns(data, runs, runs, &runs, model_.window(), OutputEnvelope::Around(data),
                   num_parameters());
}

std::vector<ResidualSegment> SsIdentified::ResidualSegments(const Dataset& data,
                                                            EvaluationStart) const {
  const std::vector<Eigen::MatrixXd> runs = FreeRuns(data);
  std::vector<ResidualSegment> out;
  const Eigen::Index w = model_.window();
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const Experiment& e = data.experiments()[k];
    if (e.samples() <= w) continue;
    ResidualSegment s{(e.y - runs[k]).bottomRows(e.samples() - w), e.u.bottomRows(e.samples() - w)};
    if (!s.e.allFinite())
      throw InputError(
          fmt::format("{}: the free run of experiment '{}' is not finite", Describe(), e.name));
    out.push_back(std::move(s));
  }
  return out;
}

nlohmann::json SsIdentified::ToJson(const nlohmann::json& provenance) const {
  return model_.ToJson(provenance);
}

std::unique_ptr<PlantModel> SsIdentified::MakePlant() const {
  return std::make_unique<SsPlant>(model_);
}

namespace {

std::vector<IdentifyOption> SsRows() {
  using O = IdentifyOption;
  const double inf = std::numeric_limits<double>::infinity();
  return {
      O::Int("states", "Neural state space: states (default: 2 per output)", "", 1, 64).Selecting(),
      O::Int("hidden", "Neural state space: tanh units of the state equation", "16", 0, 1024)
          .Selecting(),
      O::Int("output-hidden", "Neural state space: tanh units of the output map (0: linear)", "0",
             0, 1024)
          .Selecting(),
      O::Int("encoder-hidden", "Neural state space: tanh units of the encoder", "16", 0, 1024)
          .Selecting(),
      O::Int("encoder-window",
             "Neural state space: past samples the encoder reads (default: 2 states + 1)", "", 1,
             10000)
          .Selecting(),
      O::Int("horizon",
             "Neural state space: simulated steps per training subsequence, T (default: a tenth "
             "of the shortest experiment, 10..100)",
             "", 1, 100000)
          .Selecting(),
      O::Text("time",
              "Neural state space: continuous (RK4 between samples) or discrete (Euler) time",
              "continuous")
          .Selecting(),
      O::Number("time-constant",
                "Neural state space: the time scale tau of the state equation, s (the network "
                "sees time in units of tau; default: the sample time)",
                "", 0.0, inf)
          .Selecting(),
      O::Text("positions",
              "Neural state space: outputs that are positions, NAME[,NAME], 'all' or 'none' (the "
              "derivative of each is a state; the dynamics do not depend on it; default: those "
              "the data state, a manifest's 'quantity: position')")
          .Selecting(),
      O::Int("epochs", "Neural state space: most passes over the subsequences", "300", 0, 100000)
          .Selecting(),
      O::Int("batch", "Neural state space: subsequences per Adam step", "64", 1, 100000),
      O::Int("patience",
             "Neural state space: epochs without a better held-out score before stopping (the "
             "step size halves every quarter of them)",
             "40", 1, 100000),
      O::Int("ss-starts",
             "Neural state space: trainings from other initial weights; the best held-out score "
             "wins",
             "3", 1, 1000),
      O::Number("learning-rate", "Neural state space: Adam's step size", "0.01", 0.0, 1.0),
  };
}

SsTime ParseTime(const std::string& text, const std::string& where) {
  if (text == "continuous") return SsTime::kContinuous;
  if (text == "discrete") return SsTime::kDiscrete;
  throw InputError(fmt::format("{}: 'continuous' or 'discrete', not '{}'", where, text));
}

std::vector<bool> ParsePositions(const std::string& text, const std::vector<Channel>& outputs,
                                 const std::string& where) {
  std::vector<bool> pos(outputs.size(), text == "all");
  if (text.empty())  // what the data state (a manifest's "quantity: position")
    for (std::size_t j = 0; j < outputs.size(); ++j) pos[j] = outputs[j].quantity == "position";
  if (text == "all" || text == "none" || text.empty()) return pos;
  for (const std::string& name : SplitNameList(text, where)) {
    auto it = std::find_if(outputs.begin(), outputs.end(),
                           [&](const Channel& c) { return c.name == name; });
    if (it == outputs.end()) {
      std::string names;
      for (const Channel& c : outputs) names += (names.empty() ? "" : ", ") + c.name;
      throw InputError(
          fmt::format("{}: no output '{}' (the outputs: {}; or 'all')", where, name, names));
    }
    pos[static_cast<std::size_t>(it - outputs.begin())] = true;
  }
  return pos;
}

/// Standard deviation of the k-th difference of a channel over every
/// experiment, per second^k.
double DifferenceSpread(const Dataset& d, int output, int k) {
  double s = 0.0, s2 = 0.0, n = 0.0;
  for (const Experiment& e : d.experiments()) {
    Eigen::VectorXd v = e.y.col(output);
    for (int i = 0; i < k && v.size() > 1; ++i) {
      Eigen::VectorXd next = (v.tail(v.size() - 1) - v.head(v.size() - 1)) / d.sample_time_s();
      v = std::move(next);
    }
    if (v.size() < 2) continue;
    s += v.sum(), s2 += v.squaredNorm(), n += static_cast<double>(v.size());
  }
  return n > 1 ? std::sqrt(std::max(0.0, s2 / n - (s / n) * (s / n))) : 0.0;
}

/// The default time scale: per output the spread of the signal over the
/// spread of its rate (for a position, of its velocity over its
/// acceleration), the fastest over outputs, within [Ts, 1000 Ts]. The states
/// then move by about their own spread per unit of normalised time.
double DefaultTimeConstant(const Dataset& d, const std::vector<bool>& positions) {
  const double ts = d.sample_time_s();
  double tau = 1000.0 * ts;
  for (int j = 0; j < d.ny(); ++j) {
    const int k = positions[static_cast<std::size_t>(j)] ? 1 : 0;
    const double signal = DifferenceSpread(d, j, k), rate = DifferenceSpread(d, j, k + 1);
    if (signal > 0.0 && rate > 0.0) tau = std::min(tau, signal / rate);
  }
  return std::max(ts, tau);
}

SsFitOptions FitOptions(const OptionValues& o, const IdentifyRequest& r) {
  const Dataset& est = r.data.estimation;
  SsFitOptions f;
  SsShape& s = f.shape;
  s.priors.position = ParsePositions(o.Text("positions"), est.outputs(), o.Where("positions"));
  int positions = 0;
  for (bool p : s.priors.position) positions += p;
  s.nx = o.given("states") ? o.Int("states") : std::max(2 * est.ny(), 2 * positions);
  if (s.nx < 2 * positions)
    throw InputError(fmt::format("{} {}: {} position outputs need at least {} states",
                                 o.Where("states"), s.nx, positions, 2 * positions));
  s.hidden = o.Int("hidden");
  s.output_hidden = o.Int("output-hidden");
  s.encoder_hidden = o.Int("encoder-hidden");
  s.window = o.given("encoder-window") ? o.Int("encoder-window") : 2 * s.nx + 1;
  s.time = ParseTime(o.Text("time"), o.Where("time"));
  const double tau = o.given("time-constant") ? o.Number("time-constant")
                                              : DefaultTimeConstant(est, s.priors.position);
  if (!(tau > 0.0)) throw InputError(fmt::format("{}: must be positive", o.Where("time-constant")));
  s.step = est.sample_time_s() / tau;
  f.horizon = o.given("horizon") ? o.Int("horizon") : 0;
  f.max_epochs = o.Int("epochs");
  f.batch = o.Int("batch");
  f.patience = o.Int("patience");
  f.starts = o.Int("ss-starts");
  f.learning_rate = o.Number("learning-rate");
  f.seed = static_cast<std::uint64_t>(o.Int64("seed"));
  f.threads = o.Int("threads");
  f.interrupt = r.interrupt;
  if (r.progress)
    f.progress = [&r](int epoch, double loss, double) { r.progress({"adam", 0, epoch, loss}); };
  return f;
}

nlohmann::json SummaryJson(const SsModel& m, const SsFitSummary& s, const SsFitOptions& f) {
  const SsShape& sh = m.net().shape();
  return {{"structure", "ss"},
          {"description", m.Describe()},
          {"parameters", m.net().num_free()},
          {"states", sh.nx},
          {"hidden", sh.hidden},
          {"output_hidden", sh.output_hidden},
          {"encoder_hidden", sh.encoder_hidden},
          {"encoder_window", sh.window},
          {"time", sh.time == SsTime::kContinuous ? "continuous" : "discrete"},
          {"step", sh.step},
          {"horizon", s.horizon},
          {"subsequences", s.subsequences},
          {"epochs", s.epochs},
          {"best_epoch", s.best_epoch},
          {"stop", s.stop},
          {"starts", s.start_scores.size()},
          {"best_start", s.best_start},
          {"start_scores", s.start_scores},
          {"train_loss", s.train_loss},
          {"holdout_nrmse", std::isfinite(s.holdout_nrmse) ? nlohmann::json(s.holdout_nrmse)
                                                           : nlohmann::json(nullptr)},
          {"seed", f.seed},
          {"interrupted", s.interrupted}};
}

class StateSpace final : public ModelFamily {
 public:
  std::string name() const override { return "ss"; }
  std::string summary() const override {
    return "neural state space: latent states from an encoder, a linear + tanh-network state "
           "equation (continuous or discrete time), fitted by the truncated simulation loss";
  }
  std::vector<IdentifyOption> options() const override { return SsRows(); }
  std::vector<std::string> file_structures() const override { return {"ss"}; }
  std::unique_ptr<IdentifiedModel> FromJson(const nlohmann::json& j,
                                            const std::string& where) const override {
    return std::make_unique<SsIdentified>(SsModel::FromJson(j, where));
  }
  void CheckOptions(const OptionValues& o) const override {
    ParseTime(o.Text("time"), o.Where("time"));
  }
  FamilyFit Fit(const OptionValues& o, const IdentifyRequest& r) const override {
    const SsFitOptions f = FitOptions(o, r);
    if (r.status)
      r.status(fmt::format("neural state space: {} states, training by {}-step simulations",
                           f.shape.nx, f.horizon > 0 ? std::to_string(f.horizon) : "T"));
    SsFitSummary s;
    SsModel model = FitSsModel(r.data.estimation, f, &s);
    return SsFamilyFit(std::move(model), s, f);
  }
};

}  // namespace

SsFitOptions SsDefaultFitOptions(const OptionValues& common, const IdentifyRequest& r) {
  std::map<std::string, std::string> given;
  for (const char* name : {"seed", "threads"})
    if (common.given(name)) given[name] = std::to_string(common.Int64(name));
  return FitOptions(OptionValues(SsRows(), given, common.Where("")), r);
}

FamilyFit SsFamilyFit(SsModel model, const SsFitSummary& s, const SsFitOptions& f) {
  FamilyFit out;
  out.summary = SummaryJson(model, s, f);
  out.file_summary = out.summary;
  out.details = fmt::format(
      "{}\n  {} subsequences of {} steps; start {} of {} kept, its epoch {} of {} ({}), "
      "held-out free-run NRMSE {:.4g}\n",
      model.Describe(), s.subsequences, s.horizon, s.best_start, s.start_scores.size(),
      s.best_epoch, s.epochs, s.stop, s.holdout_nrmse);
  out.interrupted = s.interrupted;
  out.model = std::make_unique<SsIdentified>(std::move(model));
  return out;
}

std::shared_ptr<const ModelFamily> StateSpaceFamily() { return std::make_shared<StateSpace>(); }

}  // namespace ugv
