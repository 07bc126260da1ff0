#pragma once
// The bundled identification benchmarks run by their published protocols
// (`ugv benchmark`, docs/benchmarks.md "Identification benchmarks"): each
// case fits a model family on its estimation data, once per seed, and scores
// the free run on its validation data the way the benchmark's publications
// do (the metric, its units, the samples given as initial condition); the
// median and the best over the seeds are printed beside the published
// figures and a least-squares ARX reference fitted the same way.

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ugv/sysid/data/data_source.h"

namespace ugv {

struct PublishedResult {
  std::string method;
  double value = 0.0;
  std::string source;  ///< short citation (full references in docs/benchmarks.md)
};

struct BenchmarkCase {
  std::string name;      ///< "cascaded-tanks"
  std::string metric;    ///< "rmse" (in the output's unit) or "rrse" (= NRMSE)
  std::string unit;      ///< of the metric ("V", "rad", "" for RRSE)
  int init_window = 0;   ///< validation samples given as the initial condition, not scored
  std::string protocol;  ///< one line
  std::function<RoleSplit()> load;
  std::vector<PublishedResult> published;
};

/// Cascaded Tanks, DC motor (SysIdentPy), positioning (generated, seed 1).
/// `data_dir` holds cascaded_tanks/ and dc_motor_generator/ (the project's
/// data/benchmarks); `scratch_dir` receives the generated positioning data.
std::vector<BenchmarkCase> BundledBenchmarks(const std::string& data_dir,
                                             const std::string& scratch_dir);
/// "cascaded-tanks, dc-motor, positioning".
std::string BenchmarkCaseList();

struct BenchmarkRequest {
  std::vector<std::string> cases;  ///< names; empty: all
  std::string family;              ///< as IdentifyRequest::family ("" / "auto": the default)
  std::map<std::string, std::string> options;  ///< as IdentifyRequest::options (no "seed")
  int seeds = 5;                               ///< seeds 1 .. seeds
  std::string option_prefix;                   ///< "--" from the command line
  const std::atomic<bool>* interrupt = nullptr;
  std::function<void(const std::string&)> status;
};

struct BenchmarkRun {
  std::string name, metric, unit, description;  ///< description: of seed 1's model
  std::vector<double> values;                   ///< per seed
  std::vector<double> fit_times_s;
  double median = 0.0, best = 0.0;
  double arx = 0.0;  ///< the least-squares ARX reference (na = nb = 2, nk = 1)
  int init_window = 0;
  long long initial_samples = 0;  ///< the model's own (more than init_window: noted)
  std::vector<PublishedResult> published;
};

/// The metric of a free run: rows [skip, N) of every experiment together.
double BenchmarkMetric(const std::string& metric, const std::vector<Eigen::MatrixXd>& y,
                       const std::vector<Eigen::MatrixXd>& yhat, Eigen::Index skip);

/// Runs the request's cases (throws InputError for an unknown case or an
/// invalid request, naming it).
std::vector<BenchmarkRun> RunBenchmarks(const BenchmarkRequest& request,
                                        const std::vector<BenchmarkCase>& cases);

nlohmann::json BenchmarksJson(const std::vector<BenchmarkRun>& runs);
std::string FormatBenchmarks(const std::vector<BenchmarkRun>& runs);

}  // namespace ugv
