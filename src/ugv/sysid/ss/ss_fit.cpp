#include "ugv/sysid/ss/ss_fit.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>

#include "ugv/core/error.h"
#include "ugv/core/rng.h"

namespace ugv {

bool SsFitOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (horizon < 0) return fail("horizon must be >= 0");
  if (batch < 1) return fail("batch must be >= 1");
  if (batches_per_epoch < 1) return fail("batches_per_epoch must be >= 1");
  if (max_epochs < 0) return fail("max_epochs must be >= 0");
  if (patience < 1) return fail("patience must be >= 1");
  if (!(learning_rate > 0.0) || !std::isfinite(learning_rate))
    return fail("learning_rate must be positive");
  if (!(holdout >= 0.0 && holdout < 0.9)) return fail("holdout must be in [0, 0.9)");
  if (threads < 1) return fail("threads must be >= 1");
  if (starts < 1) return fail("starts must be >= 1");
  return true;
}

int SsDefaultHorizon(Eigen::Index shortest_training_samples, int window) {
  const Eigen::Index room = shortest_training_samples - window;
  const Eigen::Index t = std::clamp<Eigen::Index>(shortest_training_samples / 10, 10, 100);
  return static_cast<int>(std::max<Eigen::Index>(1, std::min(t, room)));
}

namespace {

/// Normalised records: the training part of each experiment and its held-out tail.
struct Records {
  std::vector<Eigen::MatrixXd> yn, un;            ///< training parts
  std::vector<Eigen::MatrixXd> held_yn, held_un;  ///< held-out tails (longer than the window)
};

Records SplitRecords(const SsModel& m, const Dataset& data, double holdout) {
  Records r;
  const int w = m.window();
  for (const Experiment& e : data.experiments()) {
    const Eigen::MatrixXd yn = m.NormaliseY(e.y), un = m.NormaliseU(e.u);
    const Eigen::Index n = e.samples();
    Eigen::Index held = static_cast<Eigen::Index>(std::floor(holdout * static_cast<double>(n)));
    if (held <= 2 * w || n - held <= 2 * w) held = 0;  // too short to split
    r.yn.push_back(yn.topRows(n - held)), r.un.push_back(un.topRows(n - held));
    if (held > 0)
      r.held_yn.push_back(yn.bottomRows(held)), r.held_un.push_back(un.bottomRows(held));
  }
  return r;
}

/// The loss and its gradient over a batch of subsequences.
class BatchLoss {
 public:
  BatchLoss(const SsNet& net, const Records& r, int horizon)
      : net_(net), r_(r), horizon_(horizon) {}

  /// Adds the gradient of `weight` times the squared normalised errors of
  /// subsequences [begin, end) to *g; returns that weighted sum.
  double Compute(const std::vector<std::pair<int, Eigen::Index>>& starts, std::size_t begin,
                 std::size_t end, double weight, SsParameters* g);

 private:
  const SsNet& net_;
  const Records& r_;
  int horizon_;
  SsTape tape_;
};

double BatchLoss::Compute(const std::vector<std::pair<int, Eigen::Index>>& starts,
                          std::size_t begin, std::size_t end, double weight, SsParameters* g) {
  const SsShape& s = net_.shape();
  const Eigen::Index nb = static_cast<Eigen::Index>(end - begin);
  Eigen::MatrixXd z(s.encoder_inputs(), nb), anchor(s.nx, nb);
  for (Eigen::Index b = 0; b < nb; ++b) {
    const auto& [rec, k] = starts[begin + static_cast<std::size_t>(b)];
    net_.EncoderInputAt(r_.yn[rec], r_.un[rec], k, z.col(b), anchor.col(b));
  }
  tape_.Clear();
  std::vector<Eigen::MatrixXd> us(static_cast<std::size_t>(horizon_)), dys(us.size());
  Eigen::MatrixXd x = net_.Encode(z, anchor, &tape_), y(s.ny, nb);
  double loss = 0.0;
  const double norm = weight;
  for (int t = 0; t < horizon_; ++t) {
    Eigen::MatrixXd& u = us[static_cast<std::size_t>(t)];
    u.resize(s.nu, nb);
    for (Eigen::Index b = 0; b < nb; ++b) {
      const auto& [rec, k] = starts[begin + static_cast<std::size_t>(b)];
      u.col(b) = r_.un[rec].row(k + t).transpose();
      y.col(b) = r_.yn[rec].row(k + t).transpose();
    }
    const Eigen::MatrixXd e = net_.Output(x, &tape_) - y;
    loss += e.squaredNorm() * norm;
    dys[static_cast<std::size_t>(t)] = (2.0 * norm) * e;
    if (t + 1 < horizon_) x = net_.Advance(x, u, &tape_);
  }
  Eigen::MatrixXd dx = Eigen::MatrixXd::Zero(s.nx, nb);
  for (int t = horizon_ - 1; t >= 0; --t) {
    const std::size_t st = static_cast<std::size_t>(t);
    if (t + 1 < horizon_) dx = net_.AdvanceBackward(tape_, st, us[st], dx, g);
    dx += net_.OutputBackward(tape_, st, dys[st], g);
  }
  net_.EncodeBackward(tape_, dx, g);
  return loss;
}

/// Mean over outputs of the held-out free runs' NRMSE (normalised units).
double HoldoutNrmse(const SsModel& m, const Records& r) {
  const int w = m.window(), ny = m.net().shape().ny;
  Eigen::VectorXd se = Eigen::VectorXd::Zero(ny), sy = se, s1 = se;
  double count = 0.0;
  for (std::size_t i = 0; i < r.held_yn.size(); ++i) {
    const Eigen::Index n = r.held_yn[i].rows();
    const std::vector<Eigen::MatrixXd> run =
        m.SimulateNormalised({{&r.held_yn[i], &r.held_un[i]}}, {w}, n - w);
    for (Eigen::Index t = 0; t < n - w; ++t) {
      const Eigen::VectorXd y = r.held_yn[i].row(w + t).transpose();
      se += (run[static_cast<std::size_t>(t)].col(0) - y).cwiseAbs2();
      sy += y.cwiseAbs2(), s1 += y;
    }
    count += static_cast<double>(n - w);
  }
  if (count == 0.0) return std::numeric_limits<double>::quiet_NaN();
  const Eigen::VectorXd var = (sy / count - (s1 / count).cwiseAbs2()).cwiseMax(1e-12);
  const double v = (se / count).cwiseQuotient(var).cwiseSqrt().mean();
  return std::isfinite(v) ? v : std::numeric_limits<double>::infinity();
}

struct Adam {
  Eigen::VectorXd m, v;
  int t = 0;
  void Step(Eigen::VectorXd& p, const Eigen::VectorXd& g, double lr) {
    constexpr double b1 = 0.9, b2 = 0.999, eps = 1e-8;
    if (m.size() == 0) m = v = Eigen::VectorXd::Zero(p.size());
    ++t;
    m = b1 * m + (1 - b1) * g;
    v = b2 * v + (1 - b2) * g.cwiseAbs2();
    const double c1 = 1.0 - std::pow(b1, t), c2 = 1.0 - std::pow(b2, t);
    p.array() -= lr * (m.array() / c1) / ((v.array() / c2).sqrt() + eps);
  }
};

std::vector<std::pair<int, Eigen::Index>> Starts(const Records& r, int window, int horizon) {
  std::vector<std::pair<int, Eigen::Index>> s;
  for (std::size_t i = 0; i < r.yn.size(); ++i)
    for (Eigen::Index k = window; k + horizon <= r.yn[i].rows(); ++k)
      s.emplace_back(static_cast<int>(i), k);
  return s;
}

void Shuffle(std::vector<std::pair<int, Eigen::Index>>& v, Rng& rng) {
  for (std::size_t i = v.size(); i > 1; --i)
    std::swap(v[i - 1], v[static_cast<std::size_t>(rng.UniformInt(0, static_cast<int>(i) - 1))]);
}

/// Subsequences per gradient block: a block's gradient does not depend on the
/// thread count, and blocks are summed in order.
constexpr std::size_t kBlock = 32;

double Epoch(SsNet& net, const Records& r, int horizon, int batch, std::size_t batches_max,
             std::vector<std::pair<int, Eigen::Index>>& starts, Rng& rng, Adam& adam, double lr,
             const Eigen::VectorXd& mask) {
  Shuffle(starts, rng);
  BatchLoss loss(net, r, horizon);
  double total = 0.0;
  std::size_t batches = 0;
  const std::size_t used = std::min(starts.size(), static_cast<std::size_t>(batch) * batches_max);
  for (std::size_t b0 = 0; b0 < used; b0 += static_cast<std::size_t>(batch)) {
    const std::size_t b1 = std::min(used, b0 + static_cast<std::size_t>(batch));
    SsParameters g = net.params().ZerosLike();
    const double weight = 1.0 / static_cast<double>((b1 - b0) * static_cast<std::size_t>(horizon) *
                                                    static_cast<std::size_t>(net.shape().ny));
    double l = 0.0;
    for (std::size_t c = b0; c < b1; c += kBlock)
      l += loss.Compute(starts, c, std::min(b1, c + kBlock), weight, &g);
    Eigen::VectorXd grad = g.Flatten().cwiseProduct(mask);
    if (!std::isfinite(l) || !grad.allFinite()) return std::numeric_limits<double>::infinity();
    const double norm = grad.norm();
    if (norm > 10.0) grad *= 10.0 / norm;  // clipped: one bad subsequence cannot throw it far
    Eigen::VectorXd p = net.params().Flatten();
    adam.Step(p, grad, lr);
    net.mutable_params().Unflatten(p);
    total += l, ++batches;
  }
  return total / static_cast<double>(std::max<std::size_t>(batches, 1));
}

/// Per output: the spread of the normalised position's rate per normalised
/// time unit (1 for an output that is not a position, or does not move).
std::vector<double> VelocityGains(const Dataset& d, const SsScaling& sc, const SsShape& shape) {
  std::vector<double> g(static_cast<std::size_t>(d.ny()), 1.0);
  const double unit = d.sample_time_s() / shape.step;  // tau, s
  for (int j = 0; j < d.ny(); ++j) {
    if (j >= static_cast<int>(shape.priors.position.size()) || !shape.priors.position[j]) continue;
    double s = 0.0, s2 = 0.0, n = 0.0;
    for (const Experiment& e : d.experiments())
      for (Eigen::Index t = 1; t < e.samples(); ++t) {
        const double rate = (e.y(t, j) - e.y(t - 1, j)) / d.sample_time_s() * unit / sc.y_scale(j);
        s += rate, s2 += rate * rate, n += 1.0;
      }
    const double spread = n > 1 ? std::sqrt(std::max(0.0, s2 / n - (s / n) * (s / n))) : 0.0;
    if (spread > 0.0 && std::isfinite(spread)) g[static_cast<std::size_t>(j)] = spread;
  }
  return g;
}

/// What every start shares: the model at its initial weights (scaling,
/// shape), the records and the subsequences.
struct Problem {
  SsShape shape;
  SsScaling scaling;
  Records records;
  int horizon = 0;
  std::vector<std::pair<int, Eigen::Index>> starts;
};

Problem Prepare(const Dataset& data, const SsFitOptions& o) {
  Problem pr;
  pr.shape = o.shape;
  pr.shape.nu = data.nu(), pr.shape.ny = data.ny();
  pr.scaling = SsScaling::Of(data);
  pr.shape.priors.velocity_gain = VelocityGains(data, pr.scaling, pr.shape);
  const SsModel m(SsNet(pr.shape, o.seed), pr.scaling, data.sample_time_s(), data.inputs(),
                  data.outputs());
  pr.records = SplitRecords(m, data, o.holdout);
  Eigen::Index shortest = std::numeric_limits<Eigen::Index>::max();
  for (const auto& y : pr.records.yn) shortest = std::min(shortest, y.rows());
  if (pr.records.yn.empty() || shortest <= pr.shape.window + 1)
    throw InputError(fmt::format(
        "neural state space: every experiment needs more than {} samples (the encoder window + 1)",
        pr.shape.window + 1));
  pr.horizon = o.horizon > 0 ? o.horizon : SsDefaultHorizon(shortest, pr.shape.window);
  pr.starts = Starts(pr.records, pr.shape.window, pr.horizon);
  if (pr.starts.empty())
    throw InputError(
        fmt::format("neural state space: no experiment holds the window ({}) and "
                    "the horizon ({} samples)",
                    pr.shape.window, pr.horizon));
  return pr;
}

/// One start: Adam from the weights of `seed`, early stopping on the held-out tails.
SsFitSummary Train(SsModel& model, const Problem& pr, const SsFitOptions& o, std::uint64_t seed,
                   bool report) {
  SsFitSummary s;
  s.horizon = pr.horizon, s.subsequences = static_cast<long long>(pr.starts.size());
  std::vector<std::pair<int, Eigen::Index>> starts = pr.starts;
  const Records& r = pr.records;
  Rng rng(seed ^ 0x9e3779b97f4a7c15ull);
  Adam adam;
  const Eigen::VectorXd mask = model.net().mask().Flatten();
  SsParameters best = model.net().params();
  const bool held = !r.held_yn.empty();
  double best_score = held ? HoldoutNrmse(model, r) : std::numeric_limits<double>::infinity();
  double lr = o.learning_rate;
  s.stop = held ? "max epochs" : "max epochs (no held-out data)";
  int since = 0;
  for (int epoch = 1; epoch <= o.max_epochs; ++epoch) {
    if (o.interrupt && o.interrupt->load()) {
      s.stop = "interrupted", s.interrupted = true;
      break;
    }
    s.train_loss =
        Epoch(model.mutable_net(), r, pr.horizon, o.batch,
              static_cast<std::size_t>(o.batches_per_epoch), starts, rng, adam, lr, mask);
    s.epochs = epoch;
    if (!std::isfinite(s.train_loss)) {  // diverged: back to the best, smaller steps
      model.mutable_net().mutable_params() = best;
      lr *= 0.5, adam = Adam();
      continue;
    }
    const double score = held ? HoldoutNrmse(model, r) : s.train_loss;
    if (report && o.progress) o.progress(epoch, s.train_loss, score);
    if (score < best_score) {
      best_score = score, best = model.net().params(), s.best_epoch = epoch, since = 0;
    } else if (++since >= o.patience) {
      s.stop = "patience";
      break;
    } else if (since % std::max(1, o.patience / 4) == 0) {
      lr *= 0.5;  // on a plateau: smaller steps
    }
  }
  model.mutable_net().mutable_params() = best;
  s.holdout_nrmse = held ? best_score : std::numeric_limits<double>::quiet_NaN();
  s.score = best_score;
  return s;
}

}  // namespace

SsModel FitSsModel(const Dataset& data, const SsFitOptions& o, SsFitSummary* summary) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError("neural state space: " + why);
  const Problem pr = Prepare(data, o);
  const int n = o.starts;
  std::vector<SsModel> models;
  for (int k = 0; k < n; ++k)  // start k: the seed's k-th stream
    models.emplace_back(
        SsNet(pr.shape, o.seed + 0x632be59bd9b4e019ull * static_cast<std::uint64_t>(k)), pr.scaling,
        data.sample_time_s(), data.inputs(), data.outputs());
  std::vector<SsFitSummary> runs(static_cast<std::size_t>(n));
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    for (int k = next++; k < n; k = next++) try {
        const auto i = static_cast<std::size_t>(k);
        runs[i] = Train(models[i], pr, o, o.seed + static_cast<std::uint64_t>(k), k == 0);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
      }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min(o.threads, n); ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  std::size_t best = 0;
  for (std::size_t k = 1; k < runs.size(); ++k)
    if (runs[k].score < runs[best].score) best = k;  // ties: the first
  SsFitSummary s = runs[best];
  s.best_start = static_cast<int>(best) + 1;
  for (const auto& r : runs) s.start_scores.push_back(r.score), s.interrupted |= r.interrupted;
  if (summary) *summary = s;
  return std::move(models[best]);
}

}  // namespace ugv
