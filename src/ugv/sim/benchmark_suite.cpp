#include "ugv/sim/benchmark_suite.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>

#include "ugv/core/error.h"
#include "ugv/sim/positioning.h"
#include "ugv/sysid/data/manifest.h"
#include "ugv/sysid/identify.h"
#include "ugv/sysid/metrics/metrics.h"

namespace ugv {

namespace {

RoleSplit CsvCase(const std::string& path, double ts) {
  DataSource s;
  s.path = s.val_path = path;
  s.inputs = {"uEst"}, s.outputs = {"yEst"}, s.sample_time_s = ts;
  s.val_inputs = {"uVal"}, s.val_outputs = {"yVal"};
  return LoadDataSource(s);
}

}  // namespace

std::vector<BenchmarkCase> BundledBenchmarks(const std::string& data_dir,
                                             const std::string& scratch_dir) {
  namespace fs = std::filesystem;
  std::vector<BenchmarkCase> c;
  const std::string tanks = (fs::path(data_dir) / "cascaded_tanks" / "dataBenchmark.csv").string();
  c.push_back(
      {"cascaded-tanks",
       "rmse",
       "V",
       5,
       "Schoukens & Noel 2017: uEst/yEst to fit, free run on uVal/yVal from 5 given samples, "
       "RMSE in V",
       [tanks] { return CsvCase(tanks, 4.0); },
       {{"polynomial NARX", 0.413, "Champneys et al. 2024"},
        {"GRU", 0.396, "Champneys et al. 2024"},
        {"nonlinear state space", 0.34, "Relan et al. 2017"},
        {"CT neural state space", 0.33, "Forgione & Piga 2021"},
        {"CT-SUBNET, median of 17", 0.299, "Beintema et al. 2023"},
        {"CT-SUBNET, best", 0.217, "Beintema et al. 2023"},
        {"grey box with overflow", 0.18, "Rogers et al. 2017"}}});
  const std::string motor =
      (fs::path(data_dir) / "dc_motor_generator" / "generator_d500.csv").string();
  c.push_back({"dc-motor",
               "rrse",
               "",
               0,
               "SysIdentPy case study: uEst/yEst to fit, free run on uVal/yVal from the model's "
               "initial lags, RRSE = |y - yhat| / |y - mean y|",
               [motor] { return CsvCase(motor, 1.0); },
               {{"SysIdentPy FROLS, case study", 0.0568, "SysIdentPy docs"},
                {"SysIdentPy FROLS, lags on a hold-out", 0.0520, "SysIdentPy docs"}}});
  const std::string pos = (fs::path(scratch_dir) / "positioning").string();
  c.push_back(
      {"positioning",
       "rmse",
       "rad",
       0,
       "the positioning generator with seed 1: multisines to fit, free run on pulses, steps and "
       "a triangle, RMSE in rad",
       [pos] {
         PositioningOptions o;
         o.seed = 1;
         WritePositioningDataset(pos, o, /*overwrite=*/true);
         return LoadManifestData((fs::path(pos) / "dataset.yaml").string());
       },
       {}});
  return c;
}

std::string BenchmarkCaseList() { return "cascaded-tanks, dc-motor, positioning"; }

double BenchmarkMetric(const std::string& metric, const std::vector<Eigen::MatrixXd>& y,
                       const std::vector<Eigen::MatrixXd>& yhat, Eigen::Index skip) {
  double se = 0.0, n = 0.0, s = 0.0, s2 = 0.0;
  for (std::size_t k = 0; k < y.size(); ++k)
    for (Eigen::Index t = skip; t < y[k].rows(); ++t) {
      const double v = y[k](t, 0), e = v - yhat[k](t, 0);
      se += e * e, s += v, s2 += v * v, n += 1.0;
    }
  if (n == 0.0) return std::numeric_limits<double>::quiet_NaN();
  if (metric == "rmse") return std::sqrt(se / n);
  return std::sqrt(se / std::max(1e-300, s2 - s * s / n));
}

namespace {

/// The case's metric of a fitted model on the validation data.
double Score(const IdentifiedModel& m, const BenchmarkCase& c, const Dataset& val) {
  std::vector<Eigen::MatrixXd> y, yhat;
  for (const Experiment& e : val.experiments()) {
    y.push_back(e.y);
    yhat.push_back(m.Run(e).simulated);
  }
  const Eigen::Index skip = std::max<Eigen::Index>(c.init_window, m.initial_samples());
  return BenchmarkMetric(c.metric, y, yhat, skip);
}

BenchmarkRun RunCase(const BenchmarkCase& c, const BenchmarkRequest& q) {
  BenchmarkRun run;
  run.name = c.name, run.metric = c.metric, run.unit = c.unit, run.init_window = c.init_window;
  run.published = c.published;
  IdentifyRequest r;
  r.data = c.load();
  r.family = q.family, r.options = q.options, r.option_prefix = q.option_prefix;
  r.interrupt = q.interrupt;
  for (int seed = 1; seed <= q.seeds; ++seed) {
    if (q.interrupt && q.interrupt->load()) break;
    if (q.status) q.status(fmt::format("{}: seed {} of {}", c.name, seed, q.seeds));
    r.options["seed"] = std::to_string(seed);
    const auto start = std::chrono::steady_clock::now();
    const IdentifyResult fit = Identify(r);
    run.fit_times_s.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    run.values.push_back(Score(*fit.model, c, r.data.validation));
    if (seed == 1)
      run.description = fit.model->Describe(), run.initial_samples = fit.model->initial_samples();
  }
  run.median = Median(run.values);
  run.best = run.values.empty() ? std::numeric_limits<double>::quiet_NaN()
                                : *std::min_element(run.values.begin(), run.values.end());
  IdentifyRequest arx;
  arx.data = std::move(r.data);
  arx.family = "arx", arx.options = {{"na", "2"}, {"nb", "2"}, {"nk", "1"}};
  run.arx = Score(*Identify(arx).model, c, arx.data.validation);
  return run;
}

}  // namespace

std::vector<BenchmarkRun> RunBenchmarks(const BenchmarkRequest& q,
                                        const std::vector<BenchmarkCase>& cases) {
  if (q.seeds < 1)
    throw InputError(fmt::format("{}seeds: must be at least 1, not {}", q.option_prefix, q.seeds));
  if (q.options.count("seed"))
    throw InputError(fmt::format("{}seed: the benchmark runs seeds 1 .. {}seeds", q.option_prefix,
                                 q.option_prefix));
  std::vector<const BenchmarkCase*> chosen;
  for (const std::string& name : q.cases) {
    auto it = std::find_if(cases.begin(), cases.end(),
                           [&](const BenchmarkCase& c) { return c.name == name; });
    if (it == cases.end())
      throw InputError(fmt::format("{}case: no benchmark '{}' (the benchmarks: {})",
                                   q.option_prefix, name, BenchmarkCaseList()));
    chosen.push_back(&*it);
  }
  if (q.cases.empty())
    for (const BenchmarkCase& c : cases) chosen.push_back(&c);
  IdentifyRequest check;
  check.family = q.family, check.options = q.options, check.option_prefix = q.option_prefix;
  check.Validate();
  std::vector<BenchmarkRun> runs;
  for (const BenchmarkCase* c : chosen) {
    if (q.interrupt && q.interrupt->load()) break;
    runs.push_back(RunCase(*c, q));
  }
  return runs;
}

nlohmann::json BenchmarksJson(const std::vector<BenchmarkRun>& runs) {
  nlohmann::json out = nlohmann::json::array();
  for (const BenchmarkRun& r : runs) {
    nlohmann::json published = nlohmann::json::array();
    for (const auto& p : r.published)
      published.push_back({{"method", p.method}, {"value", p.value}, {"source", p.source}});
    out.push_back({{"case", r.name},
                   {"metric", r.metric},
                   {"unit", r.unit},
                   {"init_window", r.init_window},
                   {"model_initial_samples", r.initial_samples},
                   {"model", r.description},
                   {"values", r.values},
                   {"fit_time_s", r.fit_times_s},
                   {"median", r.median},
                   {"best", r.best},
                   {"arx", r.arx},
                   {"published", published}});
  }
  return out;
}

std::string FormatBenchmarks(const std::vector<BenchmarkRun>& runs) {
  std::string s;
  for (const BenchmarkRun& r : runs) {
    const std::string unit = r.unit.empty() ? "" : " " + r.unit;
    s += fmt::format("{} ({}{}, validation free run{}):\n", r.name, r.metric, unit,
                     r.init_window > 0 ? fmt::format(", {} samples given", r.init_window) : "");
    std::string values;
    for (double v : r.values) values += fmt::format(" {:.4g}", v);
    s += fmt::format("  {:<46} median {:.4g}, best {:.4g}  (seeds:{})\n", "ours: " + r.description,
                     r.median, r.best, values);
    if (r.initial_samples > r.init_window && r.init_window > 0)
      s += fmt::format("  {:<46} (the model starts from {} samples, more than the protocol's {})\n",
                       "", r.initial_samples, r.init_window);
    s += fmt::format("  {:<46} {:.4g}\n", "least-squares ARX (na = nb = 2, nk = 1)", r.arx);
    for (const auto& p : r.published)
      s += fmt::format("  {:<46} {:.4g}  ({})\n", "published: " + p.method, p.value, p.source);
  }
  return s;
}

}  // namespace ugv
