#pragma once
// The Levenberg-Marquardt machinery shared by the simulation-error fits
// (refine.h for NARX maps, greybox_fit.h for grey-box models): the windows of
// multiple shooting, the progress/interrupt monitor, and one Ceres solve.

#include <ceres/ceres.h>

#include <functional>
#include <string>
#include <vector>

#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/narx/refine.h"

namespace ugv {

/// Samples [begin, end) of one experiment.
struct ShootingWindow {
  const Experiment* e;
  Eigen::Index begin, end;
};

/// Each experiment of `d` longer than `lag` cut into windows of `length`
/// samples (0 or longer than the experiment: the whole experiment). Windows
/// overlap by `lag` samples, so that every sample after the experiment's first
/// `lag` is scored exactly once; a short remainder joins the last window.
std::vector<ShootingWindow> ShootingWindows(const Dataset& d, int lag, int length);

/// Progress, interruption, and (optionally) a per-iterate hook that may stop.
class LmMonitor final : public ceres::IterationCallback {
 public:
  LmMonitor(std::string stage, int output, const RefineOptions& o,
            std::function<bool(const ceres::IterationSummary&)> hook = nullptr);
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override;
  bool interrupted = false;
  bool stopped = false;

 private:
  std::string stage_;
  int output_;
  const RefineOptions& options_;
  std::function<bool(const ceres::IterationSummary&)> hook_;
};

/// Problems with more parameters than this are solved on the normal equations
/// (dense normal Cholesky), smaller ones by dense QR.
constexpr int kNormalEquationsAbove = 200;

/// One Levenberg-Marquardt solve of `problem` (dense QR up to
/// kNormalEquationsAbove parameters, dense normal Cholesky above), the current
/// iterate kept in the parameter blocks at every iteration (the monitor's hook
/// reads it).
RefineResult RunLm(ceres::Problem& problem, int max_iterations, int threads, LmMonitor* monitor);

/// The result of a solve that ended with `message` after `iterations`
/// iterations (-1: none could start), from Ceres's summary costs (-1: not
/// evaluated; a cost that could not be evaluated becomes +inf).
RefineResult LmResult(const std::string& message, int iterations, double initial_cost,
                      double final_cost, const LmMonitor& monitor);

}  // namespace ugv
