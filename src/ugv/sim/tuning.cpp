#include "ugv/sim/tuning.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>

#include "ugv/core/error.h"
#include "ugv/core/rng.h"
#include "ugv/core/yaml_io.h"
#include "ugv/sim/recording.h"

namespace ugv {
namespace {

// The cost given to a candidate whose evaluation was interrupted: never the best.
constexpr double kUnevaluated = std::numeric_limits<double>::max();

TuneCostWeights ReadWeights(const YamlMap& y) {
  TuneCostWeights w;
  w.failure = y.Number("failure", w.failure);
  w.time_s_per_m = y.Number("time_s_per_m", w.time_s_per_m);
  w.cross_track_m = y.Number("cross_track_m", w.cross_track_m);
  w.clearance_m = y.Number("clearance_m", w.clearance_m);
  w.safe_clearance_m = y.Number("safe_clearance_m", w.safe_clearance_m);
  w.effort = y.Number("effort", w.effort);
  w.chattering = y.Number("chattering", w.chattering);
  y.RejectUnknownKeys();
  for (const double v : {w.failure, w.time_s_per_m, w.cross_track_m, w.clearance_m,
                         w.safe_clearance_m, w.effort, w.chattering})
    if (!(v >= 0) || !std::isfinite(v))
      throw InputError(
          fmt::format("{}: every weight must be finite and >= 0 (got {})", y.where(), v));
  return w;
}

// One `name: {lo, hi, log}` entry; `check(value)` throws InputError when the owner refuses a value.
TuneParameter ReadBound(const std::string& name, const YAML::Node& node, const std::string& where,
                        bool apf, const std::function<void(double)>& check) {
  const std::string at = fmt::format("{}: {} (line {})", where, name, node.Mark().line + 1);
  if (!node.IsMap())
    throw InputError(fmt::format("{}: expected {{lo: ..., hi: ...[, log: true]}} or 'fixed'", at));
  const YamlMap e(node, fmt::format("{}: {}", where, name));  // its messages add the line
  TuneParameter p;
  p.name = name;
  p.apf = apf;
  p.lo = e.Number("lo");
  p.hi = e.Number("hi");
  p.log = e.Boolean("log", false);
  e.RejectUnknownKeys();
  if (!(p.lo <= p.hi)) throw InputError(fmt::format("{}: lo = {} > hi = {}", at, p.lo, p.hi));
  if (p.log && !(p.lo > 0))
    throw InputError(fmt::format("{}: log: true needs lo > 0 (lo = {})", at, p.lo));
  for (const double v : {p.lo, p.hi}) {
    try {
      check(v);
    } catch (const InputError& err) {
      throw InputError(fmt::format("{}: bound {} refused: {}", at, v, err.what()));
    }
  }
  return p;
}

YAML::Node RequireMap(const YAML::Node& node, const std::string& where) {
  if (!node.IsMap())
    throw InputError(fmt::format("{} (line {}): must be a mapping", where, node.Mark().line + 1));
  return node;
}

// A table row's bounds as a tuned parameter.
TuneParameter FromRow(const ParameterSpec& row, std::size_t index, bool apf) {
  TuneParameter p;
  p.name = row.name;
  p.apf = apf;
  p.index = index;
  p.lo = row.tune->lo;
  p.hi = row.tune->hi;
  p.log = row.tune->log;
  return p;
}

// The rows with tuning bounds, the controller's then the APF's (start values unset).
TuneSpace TableSpace(const GncConfig& start) {
  TuneSpace space;
  space.controller = start.controller.controller;
  space.start = start;
  const ParameterTable& c = start.controller.parameters.table();
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c[i].tune) space.parameters.push_back(FromRow(c[i], i, false));
  const ParameterTable& a = *ApfParameterTable().table();
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].tune) space.parameters.push_back(FromRow(a[i], i, true));
  return space;
}

// Sets each parameter's start value; throws when one lies outside its bounds.
void CheckStart(TuneSpace& space, const std::string& where) {
  const std::vector<double> apf = ApfParameterTable().ValuesOf(space.start.apf);
  for (TuneParameter& p : space.parameters) {
    p.start = p.apf ? apf[p.index] : space.start.controller.parameters[p.index];
    if (!(p.start >= p.lo && p.start <= p.hi))
      throw InputError(
          fmt::format("{}: {}{}: the start value {} is outside [lo, hi] = [{}, {}]", where,
                      p.apf ? "apf: " : "controllers: " + space.controller + ": ", p.name,
                      FormatDouble(p.start), FormatDouble(p.lo), FormatDouble(p.hi)));
  }
}

// Replaces the bounds of `p` where it stands in the space, or adds it after the other
// parameters of its kind (the controller's before the APF's).
void Upsert(TuneSpace& space, const TuneParameter& p) {
  std::vector<TuneParameter>& v = space.parameters;
  for (TuneParameter& q : v)
    if (q.apf == p.apf && q.name == p.name) {
      q = p;
      return;
    }
  const auto first_apf =
      std::find_if(v.begin(), v.end(), [](const TuneParameter& q) { return q.apf; });
  v.insert(p.apf ? v.end() : first_apf, p);
}

// One section (`controllers: NAME:` or `apf:`) of a bounds file, checked against `table`;
// applied to `space` when given.
void ReadSection(const YAML::Node& node, const std::string& where, const ParameterTable& table,
                 bool apf, TuneSpace* space) {
  for (const auto& entry : RequireMap(node, where)) {
    const std::string key = entry.first.as<std::string>();
    const auto index = table.Find(key);
    if (!index)
      throw InputError(fmt::format("{}: unknown {} '{}' (line {}; known: {})", where,
                                   apf ? "APF parameter" : "setting", key,
                                   entry.first.Mark().line + 1, table.NameList()));
    if (entry.second.IsScalar() && entry.second.Scalar() == "fixed") {
      if (space != nullptr)
        std::erase_if(space->parameters,
                      [&](const TuneParameter& p) { return p.apf == apf && p.name == key; });
      continue;
    }
    TuneParameter p = ReadBound(key, entry.second, where, apf, [&](double v) {
      std::vector<double> values = table.Defaults();
      values[*index] = v;
      table.Check(values, table.owner());
    });
    p.index = *index;
    if (space != nullptr) Upsert(*space, p);
  }
}

}  // namespace

double TuneParameter::FromUnit(double z) const {
  z = std::clamp(z, 0.0, 1.0);
  if (log) return lo * std::exp(z * std::log(hi / lo));
  return lo + z * (hi - lo);
}

double TuneParameter::ToUnit(double x) const {
  if (hi == lo) return 0.0;
  if (log) return std::log(x / lo) / std::log(hi / lo);
  return (x - lo) / (hi - lo);
}

double RunCost(const SimMetrics& m, const Mission& mission, const TuneCostWeights& w) {
  const double length_m = std::max(1e-9, (mission.goal_m - mission.start.Position()).Norm());
  const double t_s = m.success ? m.time_s : mission.timeout_s;
  double c = (m.success ? 0.0 : w.failure) + w.time_s_per_m * t_s / length_m +
             w.cross_track_m * m.max_abs_cross_track_m;
  if (std::isfinite(m.min_clearance_m))
    c += w.clearance_m * std::max(0.0, w.safe_clearance_m - m.min_clearance_m);
  if (m.time_s > 0) c += w.effort * m.control_effort / m.time_s;
  if (m.steps > 0) c += w.chattering * m.command_total_variation / m.steps;
  return c;
}

TuneSpace DefaultTuneSpace(const GncConfig& start) {
  TuneSpace space = TableSpace(start);
  CheckStart(space, "the parameter tables' tuning bounds");
  return space;
}

TuneSpace LoadTuneSpace(const std::string& path, const GncConfig& start) {
  const YAML::Node root = LoadYamlFile(path);
  const YamlMap y(root, path);
  const int version = y.Integer("version");
  if (version != 1)
    throw InputError(
        fmt::format("{}: unsupported tuning file version {} (expected 1)", path, version));
  TuneSpace space = TableSpace(start);
  if (!y.Boolean("table_bounds", true)) space.parameters.clear();
  if (y.Has("cost")) space.weights = ReadWeights(y.Map("cost"));
  if (y.Has("controllers")) {
    const std::string where = path + ": controllers";
    for (const auto& kv : RequireMap(y.Raw("controllers"), where)) {
      const std::string cname = kv.first.as<std::string>();
      const ControllerEntry entry = FindController(cname, where + ": " + cname);
      ReadSection(kv.second, where + ": " + cname, *entry.parameters, false,
                  cname == start.controller.controller ? &space : nullptr);
    }
  }
  if (y.Has("apf"))
    ReadSection(y.Raw("apf"), path + ": apf", *ApfParameterTable().table(), true, &space);
  y.RejectUnknownKeys();
  CheckStart(space, path);
  return space;
}

GncConfig SettingsAt(const TuneSpace& space, const std::vector<double>& z) {
  UGV_DEMAND(z.size() == space.parameters.size());
  GncConfig s = space.start;
  std::vector<double> apf = ApfParameterTable().ValuesOf(s.apf);
  for (std::size_t i = 0; i < z.size(); ++i) {
    const TuneParameter& p = space.parameters[i];
    if (p.apf)
      apf[p.index] = p.FromUnit(z[i]);
    else
      s.controller.parameters.Set(p.index, p.FromUnit(z[i]));
  }
  ApfParameterTable().Set(s.apf, apf);
  return s;
}

CampaignCost EvaluateCampaign(const GncConfig& settings, const TuneCampaign& c,
                              const TuneCostWeights& weights, const TuneExecution& x) {
  if (c.runs < 1) throw InputError(fmt::format("runs per mission {} must be >= 1", c.runs));
  if (c.missions.empty()) throw InputError("the campaign has no mission");
  if (c.plants.empty()) throw InputError("the campaign has no plant");
  const ParameterValues& parameters = settings.controller.parameters;
  parameters.table().Check(parameters.values(), parameters.table().owner());
  ValidateApfParams(settings.apf, "apf");
  std::vector<Mission> missions = c.missions;
  for (Mission& m : missions) {
    m.apf = settings.apf;
    PrepareNavigation(m);  // a check only when the campaign's missions are prepared
  }
  const int n_plants = static_cast<int>(c.plants.size());
  const int n = static_cast<int>(missions.size()) * n_plants * c.runs;
  // Per run: cost, success; then the number of runs this process did not finish.
  std::vector<double> values(2 * static_cast<std::size_t>(n) + 1, 0.0);
  std::vector<char> done(static_cast<std::size_t>(n), 0);
  const int begin = x.share.Begin(n), end = x.share.End(n);
  ParallelFor(
      begin, end, x.threads,
      [&](int k) {
        // Run k: mission j, plant p, draw r; the draws depend on the mission only.
        const int j = k / (n_plants * c.runs), p = (k / c.runs) % n_plants;
        const Mission& m = missions[static_cast<std::size_t>(j)];
        const std::uint64_t seed = j == 0 ? c.seed : MixSeed(c.seed, static_cast<std::uint64_t>(j));
        const SimMetrics metrics =
            RunMonteCarloSample(m, settings.controller, c.plants[static_cast<std::size_t>(p)],
                                c.uncertainty, seed, k % c.runs);
        values[2 * static_cast<std::size_t>(k)] = RunCost(metrics, m, weights);
        values[2 * static_cast<std::size_t>(k) + 1] = metrics.success ? 1.0 : 0.0;
        done[static_cast<std::size_t>(k)] = 1;
      },
      x.stop);
  values.back() = static_cast<double>(
      std::count(done.begin() + begin, done.begin() + end, static_cast<char>(0)));
  if (x.combine) x.combine(values);
  CampaignCost out;
  out.runs = n;
  out.interrupted = values.back() > 0;
  double cost = 0.0, successes = 0.0;
  for (int k = 0; k < n; ++k) {
    cost += values[2 * static_cast<std::size_t>(k)];
    successes += values[2 * static_cast<std::size_t>(k) + 1];
  }
  out.cost = cost / n;
  out.success_rate = successes / n;
  return out;
}

// ---------------------------------------------------------------------------

struct Tuner::Impl {
  TuneSpace space;
  TuneCampaign campaign;
  TuneOptions options;
  TuneExecution execution;
  std::vector<double> best_z;
  double best_cost = kUnevaluated;
  double start_cost = kUnevaluated;
  int evaluations = 0;
  bool interrupted = false;
  std::vector<double> generation_costs;
  std::vector<TuneGeneration> history;
  std::unique_ptr<pagmo::population> population;
  std::unique_ptr<pagmo::cmaes> algorithm;
  std::string termination = "not started";

  double Cost(const std::vector<double>& z) {
    if (interrupted) return kUnevaluated;
    const CampaignCost c =
        EvaluateCampaign(SettingsAt(space, z), campaign, space.weights, execution);
    if (c.interrupted) {
      interrupted = true;
      return kUnevaluated;
    }
    ++evaluations;
    generation_costs.push_back(c.cost);
    if (c.cost < best_cost) {
      best_cost = c.cost;
      best_z = z;
    }
    return c.cost;
  }

  void Report(int generation) {
    TuneGeneration g;
    g.generation = generation;
    g.evaluations = evaluations;
    g.best_cost = best_cost;
    if (!generation_costs.empty()) {
      g.generation_best = *std::min_element(generation_costs.begin(), generation_costs.end());
      double sum = 0.0;
      for (double v : generation_costs) sum += v;
      g.generation_mean = sum / static_cast<double>(generation_costs.size());
    }
    generation_costs.clear();
    history.push_back(g);
    if (options.progress) options.progress(g);
  }
};

namespace {

// The pagmo problem: the unit box, J as the single objective.
struct TuneUdp {
  std::function<double(const std::vector<double>&)> cost;
  std::size_t dimension = 0;
  pagmo::vector_double fitness(const pagmo::vector_double& z) const { return {cost(z)}; }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    return {pagmo::vector_double(dimension, 0.0), pagmo::vector_double(dimension, 1.0)};
  }
};

}  // namespace

Tuner::Tuner(TuneSpace space, TuneCampaign campaign, TuneOptions options, TuneExecution execution)
    : impl_(std::make_unique<Impl>()) {
  if (space.parameters.empty()) throw InputError("nothing to tune: no parameter has bounds");
  if (options.generations < 1)
    throw InputError(fmt::format("generations = {} must be >= 1", options.generations));
  if (options.population < 5)
    throw InputError(fmt::format("population = {} must be >= 5 (CMA-ES)", options.population));
  if (!(options.sigma0 > 0 && options.sigma0 <= 1))
    throw InputError(fmt::format("sigma0 = {} must be in (0, 1]", options.sigma0));
  impl_->space = std::move(space);
  impl_->campaign = std::move(campaign);
  // The costmaps and first plans, built once for every evaluation.
  for (Mission& m : impl_->campaign.missions) PrepareNavigation(m);
  impl_->options = std::move(options);
  impl_->execution = std::move(execution);
}

Tuner::~Tuner() = default;

void Tuner::Initialise() {
  Impl& s = *impl_;
  const std::size_t n = s.space.parameters.size();
  std::vector<double> z0(n);
  for (std::size_t i = 0; i < n; ++i)
    z0[i] = s.space.parameters[i].ToUnit(s.space.parameters[i].start);
  const unsigned seed = static_cast<unsigned>(MixSeed(s.options.seed, 0) & 0xffffffffu);
  s.population = std::make_unique<pagmo::population>(
      pagmo::problem(TuneUdp{[&s](const std::vector<double>& z) { return s.Cost(z); }, n}), 0u,
      seed);
  Rng rng(MixSeed(s.options.seed, 1));
  for (int i = 0; i < s.options.population; ++i) {
    std::vector<double> z = z0;
    if (i > 0)
      for (double& v : z) v = std::clamp(v + s.options.sigma0 * rng.Normal(), 0.0, 1.0);
    const double cost = s.Cost(z);
    if (i == 0) s.start_cost = cost;
    s.population->push_back(z, {cost});
  }
  s.algorithm = std::make_unique<pagmo::cmaes>(
      1u, -1, -1, -1, -1, s.options.sigma0, 1e-6, 1e-6,
      /*memory=*/true, /*force_bounds=*/true,
      static_cast<unsigned>(MixSeed(s.options.seed, 2) & 0xffffffffu));
  s.termination = s.interrupted ? "interrupted during the start population" : "running";
  s.Report(0);
}

bool Tuner::Step() {
  Impl& s = *impl_;
  UGV_DEMAND(s.algorithm != nullptr);  // Initialise() first
  if (s.interrupted) return false;
  const int before = s.evaluations;
  *s.population = s.algorithm->evolve(*s.population);
  if (s.interrupted) {
    s.termination = "interrupted";
    return false;
  }
  if (s.evaluations == before) {  // cmaes returns at once once its tolerances are met
    s.termination = "converged (CMA-ES step and cost changes below 1e-6)";
    return false;
  }
  s.Report(static_cast<int>(s.history.size()));
  return true;
}

TuneResult Tuner::Result() const {
  const Impl& s = *impl_;
  TuneResult r;
  r.best_cost = s.best_cost;
  r.start_cost = s.start_cost;
  r.best = s.best_z.empty() ? s.space.start : SettingsAt(s.space, s.best_z);
  r.generations = std::max(0, static_cast<int>(s.history.size()) - 1);
  r.evaluations = s.evaluations;
  r.interrupted = s.interrupted;
  r.termination = s.termination;
  r.history = s.history;
  return r;
}

TuneResult Tune(const TuneSpace& space, const TuneCampaign& campaign, const TuneOptions& options,
                const TuneExecution& execution) {
  Tuner tuner(space, campaign, options, execution);
  tuner.Initialise();
  int g = 0;
  while (g < options.generations && tuner.Step()) ++g;
  TuneResult r = tuner.Result();
  if (g == options.generations) r.termination = fmt::format("{} generations done", g);
  return r;
}

}  // namespace ugv
