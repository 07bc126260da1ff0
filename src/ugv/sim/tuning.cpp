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
      throw InputError(fmt::format("{}: every weight must be finite and >= 0 (got {})", y.where(), v));
  return w;
}

// One `name: {lo, hi, log}` entry; `check(value)` throws InputError when the owner refuses a value.
TuneParameter ReadBound(const std::string& name, const YAML::Node& node, const std::string& where,
                        bool apf, const std::function<void(double)>& check) {
  const std::string at = fmt::format("{}: {} (line {})", where, name, node.Mark().line + 1);
  const YamlMap e(node, at);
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

TuneSpace LoadTuneSpace(const std::string& path, const GncSettings& start) {
  const YAML::Node root = LoadYamlFile(path);
  const YamlMap y(root, path);
  const int version = y.Integer("version");
  if (version != 1)
    throw InputError(fmt::format("{}: unsupported tuning file version {} (expected 1)", path, version));
  TuneSpace space;
  space.controller = start.controller;
  space.start = start;
  if (y.Has("cost")) space.weights = ReadWeights(y.Map("cost"));
  bool found = false;
  if (y.Has("controllers")) {
    const std::string where = path + ": controllers";
    for (const auto& kv : RequireMap(y.Raw("controllers"), where)) {
      const std::string cname = kv.first.as<std::string>();
      const std::string cwhere = where + ": " + cname;
      std::unique_ptr<Controller> probe;
      try {
        probe = MakeController(cname);
      } catch (const InputError& e) {
        throw InputError(fmt::format("{}: {}", cwhere, e.what()));
      }
      const ControllerSettings known = probe->Settings();
      for (const auto& entry : RequireMap(kv.second, cwhere)) {
        const std::string key = entry.first.as<std::string>();
        if (known.count(key) == 0) {
          std::string names;
          for (const auto& [k, v] : known) names += (names.empty() ? "" : ", ") + k;
          throw InputError(fmt::format("{}: unknown setting '{}' (line {}; known: {})", cwhere, key,
                                       entry.first.Mark().line + 1, names));
        }
        TuneParameter p = ReadBound(key, entry.second, cwhere, false, [&](double v) {
          MakeController(cname, {{key, v}});
        });
        if (cname == start.controller) space.parameters.push_back(p);
      }
      found = found || cname == start.controller;
    }
  }
  if (y.Has("apf")) {
    const std::string where = path + ": apf";
    const std::vector<std::string> names = ApfSettingNames();
    for (const auto& entry : RequireMap(y.Raw("apf"), where)) {
      const std::string key = entry.first.as<std::string>();
      if (std::find(names.begin(), names.end(), key) == names.end()) {
        std::string known;
        for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
        throw InputError(fmt::format("{}: unknown APF parameter '{}' (line {}; known: {})", where, key,
                                     entry.first.Mark().line + 1, known));
      }
      space.parameters.push_back(ReadBound(key, entry.second, where, true, [&](double v) {
        WithApfSettings(ApfParams{}, {{key, v}}, "");
      }));
    }
  }
  y.RejectUnknownKeys();
  if (!found) {
    std::string names;
    for (const auto& [k, v] : start.controller_settings)
      names += fmt::format("{}{} (now {})", names.empty() ? "" : ", ", k, FormatDouble(v));
    throw InputError(fmt::format(
        "{}: no bounds for controller '{}' (add controllers: {}: with any of: {})", path,
        start.controller, start.controller, names));
  }
  for (TuneParameter& p : space.parameters) {
    const ControllerSettings& values = p.apf ? start.apf : start.controller_settings;
    const auto it = values.find(p.name);
    UGV_DEMAND(it != values.end());  // the start holds every setting
    p.start = it->second;
    if (!(p.start >= p.lo && p.start <= p.hi))
      throw InputError(fmt::format("{}: {}{}: the start value {} is outside [lo, hi] = [{}, {}]",
                                   path, p.apf ? "apf: " : "controllers: " + start.controller + ": ",
                                   p.name, FormatDouble(p.start), FormatDouble(p.lo),
                                   FormatDouble(p.hi)));
  }
  return space;
}

GncSettings SettingsAt(const TuneSpace& space, const std::vector<double>& z) {
  UGV_DEMAND(z.size() == space.parameters.size());
  GncSettings s = space.start;
  for (std::size_t i = 0; i < z.size(); ++i) {
    const TuneParameter& p = space.parameters[i];
    (p.apf ? s.apf : s.controller_settings)[p.name] = p.FromUnit(z[i]);
  }
  return s;
}

CampaignCost EvaluateCampaign(const GncSettings& settings, const TuneCampaign& c,
                              const TuneCostWeights& weights, const TuneExecution& x) {
  if (c.runs < 1) throw InputError(fmt::format("runs per mission {} must be >= 1", c.runs));
  if (c.missions.empty()) throw InputError("the campaign has no mission");
  if (c.plants.empty()) throw InputError("the campaign has no plant");
  std::vector<Mission> missions;
  for (const Mission& m : c.missions) missions.push_back(ApplyGncSettings(m, settings, m.name));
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
        const SimMetrics metrics = RunMonteCarloSample(m, settings.controller, c.plants[static_cast<std::size_t>(p)],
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
  impl_->options = std::move(options);
  impl_->execution = std::move(execution);
}

Tuner::~Tuner() = default;

void Tuner::Initialise() {
  Impl& s = *impl_;
  const std::size_t n = s.space.parameters.size();
  std::vector<double> z0(n);
  for (std::size_t i = 0; i < n; ++i) z0[i] = s.space.parameters[i].ToUnit(s.space.parameters[i].start);
  const unsigned seed = static_cast<unsigned>(MixSeed(s.options.seed, 0) & 0xffffffffu);
  s.population = std::make_unique<pagmo::population>(pagmo::problem(TuneUdp{[&s](const std::vector<double>& z) { return s.Cost(z); }, n}), 0u, seed);
  Rng rng(MixSeed(s.options.seed, 1));
  for (int i = 0; i < s.options.population; ++i) {
    std::vector<double> z = z0;
    if (i > 0)
      for (double& v : z) v = std::clamp(v + s.options.sigma0 * rng.Normal(), 0.0, 1.0);
    const double cost = s.Cost(z);
    if (i == 0) s.start_cost = cost;
    s.population->push_back(z, {cost});
  }
  s.algorithm = std::make_unique<pagmo::cmaes>(1u, -1, -1, -1, -1, s.options.sigma0, 1e-6, 1e-6,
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
