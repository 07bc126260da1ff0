#include "ugv/sysid/narx/lm_run.h"

#include <glog/logging.h>

#include <algorithm>
#include <limits>
#include <mutex>

namespace ugv {

std::vector<ShootingWindow> ShootingWindows(const Dataset& d, int lag, int length) {
  std::vector<ShootingWindow> out;
  for (const auto& e : d.experiments()) {
    const Eigen::Index n = e.samples();
    if (n <= lag) continue;
    if (length <= 0 || length >= n) {
      out.push_back({&e, 0, n});
      continue;
    }
    const Eigen::Index step = std::max<Eigen::Index>(1, length - lag);
    for (Eigen::Index b = 0; b + lag < n; b += step) {
      Eigen::Index end = std::min(n, b + length);
      if (n - end < step / 2) end = n;
      out.push_back({&e, b, end});
      if (end == n) break;
    }
  }
  return out;
}

LmMonitor::LmMonitor(std::string stage, int output, const RefineOptions& o,
                     std::function<bool(const ceres::IterationSummary&)> hook)
    : stage_(std::move(stage)), output_(output), options_(o), hook_(std::move(hook)) {}

ceres::CallbackReturnType LmMonitor::operator()(const ceres::IterationSummary& s) {
  if (options_.progress) options_.progress({stage_, output_, s.iteration, s.cost});
  if (options_.interrupt && options_.interrupt->load()) {
    interrupted = true;
    return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
  }
  if (hook_ && !hook_(s)) {
    stopped = true;
    return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
  }
  return ceres::SOLVER_CONTINUE;
}

RefineResult RunLm(ceres::Problem& problem, int max_iterations, int threads, LmMonitor* monitor) {
  // Ceres reports rejected steps (e.g. a failed Cholesky on an ill-conditioned
  // trial step) through glog on stderr; the outcome is in the summary already.
  static std::once_flag quiet;
  std::call_once(quiet, [] { FLAGS_minloglevel = google::GLOG_FATAL; });
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  // Normal equations are much cheaper for the tall Jacobians of large
  // networks; small problems afford the better-conditioned QR. (CGNR was
  // tried: the ill-conditioned network problems need so many conjugate-
  // gradient steps that it is slower.)
  so.linear_solver_type = problem.NumParameters() > kNormalEquationsAbove
                              ? ceres::DENSE_NORMAL_CHOLESKY
                              : ceres::DENSE_QR;
  so.max_num_iterations = max_iterations;
  so.function_tolerance = 1e-7;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-9;
  so.num_threads = std::max(1, threads);
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.update_state_every_iteration = true;  // the hook reads the current iterate
  so.callbacks.push_back(monitor);
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  return LmResult(summary.message, static_cast<int>(summary.iterations.size()) - 1,
                  summary.initial_cost, summary.final_cost, *monitor);
}

RefineResult LmResult(const std::string& message, int iterations, double initial_cost,
                      double final_cost, const LmMonitor& monitor) {
  RefineResult r;
  r.termination = monitor.interrupted ? "interrupted" : message;
  r.iterations = iterations;
  r.initial_cost = initial_cost;
  r.final_cost = final_cost;
  // Ceres reports -1 for a cost it could not evaluate (a non-finite free run
  // at the start): that is the worst cost, not the best.
  if (!(r.final_cost >= 0.0)) {
    if (!(r.initial_cost >= 0.0)) r.initial_cost = std::numeric_limits<double>::infinity();
    r.final_cost = std::numeric_limits<double>::infinity();
  }
  r.interrupted = monitor.interrupted;
  return r;
}

}  // namespace ugv
