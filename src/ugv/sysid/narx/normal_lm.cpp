#include "ugv/sysid/narx/normal_lm.h"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "ugv/core/parallel.h"

namespace ugv {
namespace {

// Ceres 2.1's Solver::Options defaults, and the tolerances RunLm sets.
constexpr double kFunctionTolerance = 1e-7;
constexpr double kGradientTolerance = 1e-12;
constexpr double kParameterTolerance = 1e-9;
constexpr double kInitialRadius = 1e4;
constexpr double kMaxRadius = 1e16;
constexpr double kMinRadius = 1e-32;
constexpr double kMinRelativeDecrease = 1e-3;
constexpr double kMinDiagonal = 1e-6;
constexpr double kMaxDiagonal = 1e32;
constexpr int kMaxInvalidSteps = 5;
constexpr double kMaxCost = std::numeric_limits<double>::max();
/// Rows per evaluation task (the cost is summed per task, then over tasks in order).
constexpr Eigen::Index kEvaluationRows = 512;
/// Rows of the Jacobian evaluated before they are added to the Gram sums: a
/// multiple of kGramRowBlock and of kEvaluationRows.
constexpr Eigen::Index kChunkRows = 16 * kGramRowBlock;
static_assert(kChunkRows % kEvaluationRows == 0);

// The names follow Ceres's TrustRegionMinimizer and LevenbergMarquardtStrategy.
class NormalLm {
 public:
  NormalLm(const DenseResiduals& problem, Eigen::VectorXd& theta, int max_iterations, int threads,
           LmMonitor* monitor)
      : problem_(problem),
        theta_(theta),
        start_(theta),
        x_(theta),
        p_(problem.parameters()),
        max_iterations_(max_iterations),
        threads_(std::max(1, threads)),
        monitor_(*monitor),
        gram_(p_ + 1) {}

  RefineResult Run() {
    Minimize();
    if (failed_) theta_ = start_;  // Ceres keeps the user's parameters when the solve fails
    return LmResult(message_, iterations_ - 1, initial_cost_, final_cost_, monitor_);
  }

 private:
  void Minimize();
  /// One iteration after the first: false when the solve ends in it.
  bool Iterate(ceres::IterationSummary& s);
  /// The cost of the residuals at x, and with `gram` [J r]'[J r] into gram_;
  /// false if a residual or derivative is not finite.
  bool Evaluate(const Eigen::VectorXd& x, bool gram, double* cost);
  /// Rows [begin, end) of the residuals (and with `chunk`, of [J r], into
  /// chunk_ from its first row): their cost into task_cost, in tasks of
  /// kEvaluationRows rows on the threads.
  bool EvaluateRows(const Eigen::VectorXd& x, Eigen::Index begin, Eigen::Index end, bool chunk,
                    std::vector<double>& task_cost);
  /// What follows from gram_; the Jacobi scaling on the first call.
  void FormNormalEquations(ceres::IterationSummary& s);
  /// The Levenberg-Marquardt step: false if the linear solve fails.
  bool ComputeStep();
  /// Records the iteration and runs the callbacks and convergence tests:
  /// false when the solve ends.
  bool Finalize(ceres::IterationSummary& s);
  void Fail(const std::string& message) {
    message_ = message;
    failed_ = true;
  }
  void StepRejected() {
    radius_ /= decrease_factor_;
    decrease_factor_ *= 2.0;
    reuse_diagonal_ = true;
  }

  const DenseResiduals& problem_;
  Eigen::VectorXd& theta_;
  const Eigen::VectorXd start_;
  Eigen::VectorXd x_, candidate_;
  const int p_;
  const int max_iterations_;
  const int threads_;
  LmMonitor& monitor_;
  PanelMatrix chunk_;              // rows of [J r] at x_
  GramSum gram_;                   // [J r]'[J r] at x_
  Eigen::MatrixXd jtj_;            // scaled J'J
  Eigen::VectorXd jtr_, scaling_;  // scaled J'r; Jacobi scaling
  Eigen::VectorXd diagonal_, step_, delta_;
  double x_norm_ = -1.0;  // as Ceres: unset until the first successful step
  double x_cost_ = kMaxCost, minimum_cost_ = kMaxCost;
  double initial_cost_ = -1.0, final_cost_ = -1.0;
  double model_cost_change_ = 0.0;
  double radius_ = kInitialRadius, decrease_factor_ = 2.0;
  bool reuse_diagonal_ = false, failed_ = false;
  int invalid_steps_ = 0, iterations_ = 0;
  std::string message_;
};

bool NormalLm::EvaluateRows(const Eigen::VectorXd& x, Eigen::Index begin, Eigen::Index end,
                            bool chunk, std::vector<double>& task_cost) {
  const int tasks = static_cast<int>((end - begin + kEvaluationRows - 1) / kEvaluationRows);
  task_cost.assign(static_cast<std::size_t>(tasks), 0.0);
  std::atomic<bool> ok{true};
  RunParallel(tasks, threads_, [&](int k) {
    const Eigen::Index b = begin + k * kEvaluationRows, e = std::min(end, b + kEvaluationRows);
    std::vector<double> r(static_cast<std::size_t>(e - b));
    if (!problem_.Evaluate(x.data(), b, e, r.data(), chunk ? &chunk_ : nullptr, b - begin)) {
      ok = false;
      return;
    }
    double c = 0.0;
    for (double v : r) c += v * v;
    task_cost[static_cast<std::size_t>(k)] = 0.5 * c;
    if (chunk)
      for (Eigen::Index t = b; t < e; ++t)
        chunk_(t - begin, p_) = r[static_cast<std::size_t>(t - b)];
  });
  return ok;
}

bool NormalLm::Evaluate(const Eigen::VectorXd& x, bool gram, double* cost) {
  const Eigen::Index n = problem_.rows();
  // Without the Gram sums, all rows at once; with them, a chunk at a time.
  // The tasks are the same rows either way, so is the cost.
  const Eigen::Index step = gram ? kChunkRows : std::max<Eigen::Index>(n, 1);
  if (gram) {
    gram_.Clear();
    if (chunk_.rows() == 0) chunk_ = PanelMatrix(std::min(n, kChunkRows), p_ + 1);
  }
  std::vector<double> task_cost;
  *cost = 0.0;
  for (Eigen::Index c0 = 0; c0 < n; c0 += step) {
    const Eigen::Index c1 = std::min(n, c0 + step);
    if (!EvaluateRows(x, c0, c1, gram, task_cost)) return false;
    for (double c : task_cost) *cost += c;
    if (gram) gram_.Add(chunk_, c1 - c0, threads_);
  }
  return true;
}

void NormalLm::FormNormalEquations(ceres::IterationSummary& s) {
  const Eigen::MatrixXd g = gram_.Result();
  const Eigen::VectorXd gradient = g.col(p_).head(p_);  // J'r, unscaled
  if (scaling_.size() == 0)
    scaling_ = (1.0 + g.diagonal().head(p_).array().sqrt()).inverse().matrix();
  jtj_ = scaling_.asDiagonal() * g.topLeftCorner(p_, p_) * scaling_.asDiagonal();
  jtr_ = scaling_.cwiseProduct(gradient);
  // Ceres measures the gradient as |x - Plus(x, -gradient)|.
  const Eigen::VectorXd moved = x_ - (x_ + (-gradient));
  s.gradient_max_norm = moved.lpNorm<Eigen::Infinity>();
  s.gradient_norm = moved.norm();
}

bool NormalLm::ComputeStep() {
  if (!reuse_diagonal_) diagonal_ = jtj_.diagonal().cwiseMax(kMinDiagonal).cwiseMin(kMaxDiagonal);
  reuse_diagonal_ = true;
  const Eigen::VectorXd lm_diagonal = (diagonal_ / radius_).array().sqrt();
  Eigen::MatrixXd lhs = jtj_;
  lhs.diagonal() += lm_diagonal.array().square().matrix();
  const Eigen::LLT<Eigen::MatrixXd> llt(lhs);
  if (llt.info() != Eigen::Success) return false;
  step_ = -llt.solve(jtr_);
  if (!step_.allFinite()) return false;
  // -(J step)'(r + J step / 2), with J'J and J'r.
  model_cost_change_ = -(step_.dot(jtr_) + 0.5 * step_.dot(jtj_ * step_));
  return true;
}

bool NormalLm::Finalize(ceres::IterationSummary& s) {
  if (s.step_is_successful && x_cost_ < minimum_cost_) {
    minimum_cost_ = x_cost_;
    theta_ = x_;
  }
  s.trust_region_radius = radius_;
  ++iterations_;
  final_cost_ = std::min(final_cost_, s.cost);
  if (monitor_(s) != ceres::SOLVER_CONTINUE) {
    message_ = "User callback returned SOLVER_TERMINATE_SUCCESSFULLY.";
    return false;
  }
  if (s.iteration >= max_iterations_) {
    message_ =
        fmt::format("Maximum number of iterations reached. Number of iterations: {}.", s.iteration);
    return false;
  }
  if (s.step_is_successful && s.gradient_max_norm <= kGradientTolerance) {
    message_ = fmt::format("Gradient tolerance reached. Gradient max norm: {:e} <= {:e}",
                           s.gradient_max_norm, kGradientTolerance);
    return false;
  }
  if (radius_ <= kMinRadius) {
    message_ = fmt::format("Minimum trust region radius reached. Trust region radius: {:e} <= {:e}",
                           radius_, kMinRadius);
    return false;
  }
  return true;
}

void NormalLm::Minimize() {
  ceres::IterationSummary s;
  if (!Evaluate(x_, true, &x_cost_)) return Fail("Residual and Jacobian evaluation failed.");
  initial_cost_ = final_cost_ = x_cost_;
  s.iteration = 0;
  s.step_is_valid = s.step_is_successful = true;
  s.cost = x_cost_;
  FormNormalEquations(s);
  while (Finalize(s))
    if (!Iterate(s)) return;
}

bool NormalLm::Iterate(ceres::IterationSummary& s) {
  const ceres::IterationSummary previous = s;
  s = ceres::IterationSummary();
  s.iteration = previous.iteration + 1;
  s.gradient_max_norm = previous.gradient_max_norm;
  s.gradient_norm = previous.gradient_norm;
  s.step_is_valid = ComputeStep() && model_cost_change_ > 0.0;
  if (!s.step_is_valid) {
    if (++invalid_steps_ >= kMaxInvalidSteps) {
      Fail(
          fmt::format("Number of consecutive invalid steps more than "
                      "Solver::Options::max_num_consecutive_invalid_steps: {}",
                      kMaxInvalidSteps));
      return false;
    }
    StepRejected();
    s.cost = x_cost_;
    return true;
  }
  invalid_steps_ = 0;
  delta_ = step_.cwiseProduct(scaling_);
  candidate_ = x_ + delta_;
  double candidate_cost = kMaxCost;
  if (!Evaluate(candidate_, false, &candidate_cost)) candidate_cost = kMaxCost;
  s.step_norm = (x_ - candidate_).norm();
  if (s.step_norm <= kParameterTolerance * (x_norm_ + kParameterTolerance)) {
    message_ = fmt::format("Parameter tolerance reached. Relative step_norm: {:e} <= {:e}.",
                           s.step_norm / (x_norm_ + kParameterTolerance), kParameterTolerance);
    return false;
  }
  s.cost_change = x_cost_ - candidate_cost;
  if (std::fabs(s.cost_change) <= kFunctionTolerance * x_cost_) {
    message_ = fmt::format("Function tolerance reached. |cost_change|/cost: {:e} <= {:e}",
                           std::fabs(s.cost_change) / x_cost_, kFunctionTolerance);
    return false;
  }
  // Ceres's step quality; without non-monotonic steps its historical ratio is this one.
  s.relative_decrease = candidate_cost >= kMaxCost
                            ? std::numeric_limits<double>::lowest()
                            : (x_cost_ - candidate_cost) / model_cost_change_;
  if (!(s.relative_decrease > kMinRelativeDecrease)) {
    s.cost = candidate_cost;
    StepRejected();
    return true;
  }
  x_ = candidate_;
  x_norm_ = x_.norm();
  // After the last iteration nothing reads the Jacobian; the cost at x_ is the candidate's.
  x_cost_ = candidate_cost;
  if (s.iteration < max_iterations_) {
    if (!Evaluate(x_, true, &x_cost_)) {
      Fail("Residual and Jacobian evaluation failed.");
      return false;
    }
    FormNormalEquations(s);
  }
  s.cost = x_cost_;
  s.step_is_successful = true;
  radius_ =
      std::min(kMaxRadius,
               radius_ / std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * s.relative_decrease - 1.0, 3)));
  decrease_factor_ = 2.0;
  reuse_diagonal_ = false;
  return true;
}

}  // namespace

RefineResult RunNormalLm(const DenseResiduals& problem, Eigen::VectorXd& theta, int max_iterations,
                         int threads, LmMonitor* monitor) {
  return NormalLm(problem, theta, max_iterations, threads, monitor).Run();
}

}  // namespace ugv
