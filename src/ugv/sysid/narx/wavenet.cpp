#include "ugv/sysid/narx/wavenet.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <map>
#include <vector>

#include "ugv/core/error.h"
#include "ugv/sysid/narx/network_init.h"
#include "ugv/sysid/narx/nonlinearity_kind.h"

namespace ugv {

// ExpBatch and the value path below are compiled twice, for AVX2 and for the baseline, and
// the CPU's version is chosen when the program loads: the same operations in the same
// order (the avx2 target has no FMA), so the same numbers, ~1.4x faster (docs/benchmarks.md).
__attribute__((target_clones("avx2", "default"))) void ExpBatch(const double* x, double* out,
                                                                int n) {
  constexpr double kLog2e = 0x1.71547652b82fep0;
  // ln2 = kLn2Hi + kLn2Lo (fdlibm): kLn2Hi has 32 significant bits, so
  // m kLn2Hi is exact for the |m| <= 1076 used here.
  constexpr double kLn2Hi = 0x1.62e42feep-1;
  constexpr double kLn2Lo = 0x1.a39ef35793c76p-33;
  // Adding 1.5 * 2^52 rounds to an integer held in the low mantissa bits.
  constexpr double kShift = 0x1.8p52;
  // exp(-746) rounds to 0; below, the result stays 0 as for std::exp.
  constexpr double kMin = -746.0;
  // Taylor coefficients 1/k!, k = 2..12 (the factorials are exact, so each
  // quotient is the correctly rounded coefficient).
  constexpr double kC2 = 1.0 / 2, kC3 = 1.0 / 6, kC4 = 1.0 / 24, kC5 = 1.0 / 120, kC6 = 1.0 / 720,
                   kC7 = 1.0 / 5040, kC8 = 1.0 / 40320, kC9 = 1.0 / 362880, kC10 = 1.0 / 3628800,
                   kC11 = 1.0 / 39916800, kC12 = 1.0 / 479001600;
  constexpr std::int64_t kShiftBits = std::bit_cast<std::int64_t>(kShift);
  // The clamp is a loop of its own: fused with the arithmetic below, GCC
  // (with the default -ftrapping-math) duplicates the arithmetic into both
  // arms of the select and then does not vectorise. NaN < kMin is false, so
  // NaN goes on and comes out as NaN.
  for (int i = 0; i < n; ++i) out[i] = x[i] < kMin ? kMin : x[i];
  for (int i = 0; i < n; ++i) {
    const double xc = out[i];
    const double kd = xc * kLog2e + kShift;
    const double m = kd - kShift;
    const double r = (xc - m * kLn2Hi) - m * kLn2Lo;
    // Estrin's scheme (sums of pairs times r^2, r^4, r^8): the same number of
    // operations as Horner's but a quarter of its dependency chain.
    const double r2 = r * r, r4 = r2 * r2, r8 = r4 * r4;
    const double p01 = 1.0 + r, p23 = kC2 + kC3 * r, p45 = kC4 + kC5 * r, p67 = kC6 + kC7 * r,
                 p89 = kC8 + kC9 * r, p1011 = kC10 + kC11 * r;
    const double p03 = p01 + p23 * r2, p47 = p45 + p67 * r2, p811 = p89 + p1011 * r2;
    const double p07 = p03 + p47 * r4, p812 = p811 + kC12 * r4;
    const double p = p07 + p812 * r8;
    // 2^m = 2^m1 2^m2 with m1 = m/2 rounded, both normal for m in
    // [-1076, 1023] and built in the exponent bits; the first product is
    // exact, the second rounds only where the result is subnormal.
    const std::int64_t mi = std::bit_cast<std::int64_t>(kd) - kShiftBits;
    const std::int64_t m1 = std::bit_cast<std::int64_t>(m * 0.5 + kShift) - kShiftBits;
    const double s1 = std::bit_cast<double>(static_cast<std::uint64_t>(m1 + 1023) << 52);
    const double s2 = std::bit_cast<double>(static_cast<std::uint64_t>(mi - m1 + 1023) << 52);
    out[i] = p * s1 * s2;
  }
}

WaveletNetwork::WaveletNetwork(RegressorProjection p, int scaling_units, int wavelet_units,
                               Eigen::VectorXd theta)
    : Nonlinearity(std::move(p), std::move(theta)),
      scaling_units_(scaling_units),
      wavelet_units_(wavelet_units) {
  UGV_DEMAND(scaling_units_ >= 0 && wavelet_units_ >= 0);
  UGV_DEMAND(theta_.size() == ParameterCount(projection_.dim(), units()));
  Pack();
}

void WaveletNetwork::Pack() {
  const int q = projection_.dim(), n_units = units(), stride = unit_size();
  packed_a_.resize(static_cast<std::size_t>(n_units));
  packed_b2_.resize(static_cast<std::size_t>(n_units));
  packed_c_.resize(static_cast<std::size_t>(n_units) * static_cast<std::size_t>(q));
  for (int k = 0; k < n_units; ++k) {
    const double* u = theta_.data() + 1 + q + k * stride;
    packed_a_[static_cast<std::size_t>(k)] = u[0];
    packed_b2_[static_cast<std::size_t>(k)] = u[1] * u[1];
    for (int i = 0; i < q; ++i)
      packed_c_[static_cast<std::size_t>(i) * static_cast<std::size_t>(n_units) +
                static_cast<std::size_t>(k)] = u[2 + i];
  }
}

__attribute__((target_clones("avx2", "default"))) double WaveletNetwork::EvaluateValue(
    const double* x) const {
  const int q = projection_.dim();
  UGV_DEMAND(q <= 256);
  double xq[256];
  Project(x, xq);
  const double* theta = theta_.data();
  double y = theta[0];
  for (int c = 0; c < q; ++c) y += xq[c] * theta[1 + c];
  const int n_units = units();
  const double qd = static_cast<double>(q);
  // Units in blocks, so that the scratch arrays stay on the stack. Per unit
  // the operations and their order are those of the derivative path, except
  // for the exponential.
  constexpr int kBlock = 64;
  double s[kBlock], rho[kBlock], arg[kBlock], e[kBlock];
  double sum[4] = {0.0, 0.0, 0.0, 0.0};
  for (int k0 = 0; k0 < n_units; k0 += kBlock) {
    const int m = std::min(kBlock, n_units - k0);
    const double* coef = packed_a_.data() + k0;  // a_k of this block
    {
      const std::size_t nu = static_cast<std::size_t>(n_units);
      const double* pc = packed_c_.data() + k0;
      const double* pb2 = packed_b2_.data() + k0;
      // s starts as the first square rather than 0 + it (the same number)
      // so that no loop only clears s.
      if (q == 0)
        for (int j = 0; j < m; ++j) s[j] = 0.0;
      for (int i = 0; i < q; ++i) {
        const double xi = xq[i];
        const double* ci = pc + static_cast<std::size_t>(i) * nu;
        if (i == 0) {
          for (int j = 0; j < m; ++j) {
            const double v = xi - ci[j];
            s[j] = v * v;
          }
        } else {
          for (int j = 0; j < m; ++j) {
            const double v = xi - ci[j];
            s[j] += v * v;
          }
        }
      }
      for (int j = 0; j < m; ++j) rho[j] = pb2[j] * s[j];
    }
    for (int j = 0; j < m; ++j) arg[j] = -0.5 * rho[j];
    ExpBatch(arg, e, m);
    // The first scaling_units_ units are scaling functions, the rest wavelets.
    const int n_scaling = std::clamp(scaling_units_ - k0, 0, m);
    for (int j = 0; j < n_scaling; ++j) e[j] = coef[j] * e[j];
    for (int j = n_scaling; j < m; ++j) e[j] = coef[j] * ((qd - rho[j]) * e[j]);
    // Four partial sums: one running sum would make the loop wait for each
    // addition (the order differs from the derivative path's by rounding only).
    int j = 0;
    for (; j + 4 <= m; j += 4) {
      sum[0] += e[j];
      sum[1] += e[j + 1];
      sum[2] += e[j + 2];
      sum[3] += e[j + 3];
    }
    for (; j < m; ++j) sum[j % 4] += e[j];
  }
  return y + ((sum[0] + sum[1]) + (sum[2] + sum[3]));
}

std::string WaveletNetwork::Describe() const {
  return fmt::format("wavenet {} units ({} scaling, {} wavelets)", units(), scaling_units_,
                     wavelet_units_);
}

double WaveletNetwork::Evaluate(const double* theta, const double* x, double* dtheta,
                                double* dx) const {
  // At an explicit theta (the search's) the code below is kept as it was.
  if (theta == theta_.data() && !dtheta && !dx) return EvaluateValue(x);
  const int q = projection_.dim();
  UGV_DEMAND(q <= 256);
  double xq[256];
  double dxq[256];
  Project(x, xq);
  double y = theta[0];
  for (int c = 0; c < q; ++c) y += xq[c] * theta[1 + c];
  if (dtheta) {
    dtheta[0] = 1.0;
    for (int c = 0; c < q; ++c) dtheta[1 + c] = xq[c];
  }
  if (dx)
    for (int c = 0; c < q; ++c) dxq[c] = theta[1 + c];
  const int stride = 2 + q;
  const double qd = static_cast<double>(q);
  const int n_units = units();
  for (int k = 0; k < n_units; ++k) {
    const int base = 1 + q + k * stride;
    const double* u = theta + base;
    const double a = u[0], b = u[1];
    const double* c = u + 2;
    double s = 0.0;
    for (int i = 0; i < q; ++i) {
      const double v = xq[i] - c[i];
      s += v * v;
    }
    const double rho = b * b * s;  // |z|^2 with z = b (xq - c)
    const double e = std::exp(-0.5 * rho);
    const bool scaling = k < scaling_units_;
    const double h = scaling ? e : (qd - rho) * e;
    y += a * h;
    if (!dtheta && !dx) continue;
    const double dh_drho = scaling ? -0.5 * e : -0.5 * e * (2.0 + qd - rho);
    const double g = a * dh_drho;  // dF/drho
    if (dtheta) {
      double* d = dtheta + base;
      d[0] = h;
      d[1] = g * 2.0 * b * s;
      const double w = -2.0 * g * b * b;  // drho/dc_i = -2 b^2 (xq_i - c_i)
      for (int i = 0; i < q; ++i) d[2 + i] = w * (xq[i] - c[i]);
    }
    if (dx) {
      const double w = 2.0 * g * b * b;
      for (int i = 0; i < q; ++i) dxq[i] += w * (xq[i] - c[i]);
    }
  }
  if (dx) BackProject(dxq, dx);
  return y;
}

namespace {

/// Scratch of EvaluateRows: the units' parameters at its theta laid out by
/// field (as Pack lays out theta_), and per-unit values of one row.
struct UnitRows {
  UnitRows(const double* theta, int q, int n_units) : n(static_cast<std::size_t>(n_units)) {
    for (auto* v : {&a, &b, &b2, &s, &rho, &e, &h, &db, &w}) v->resize(n);
    c.resize(n * static_cast<std::size_t>(q));
    for (std::size_t k = 0; k < n; ++k) {
      const double* u = theta + 1 + q + static_cast<std::ptrdiff_t>(k) * (2 + q);
      a[k] = u[0];
      b[k] = u[1];
      b2[k] = u[1] * u[1];
      for (int i = 0; i < q; ++i) c[static_cast<std::size_t>(i) * n + k] = u[2 + i];
    }
  }
  std::size_t n;
  std::vector<double> a, b, b2, c;          // c_k,i at [i * n + k]
  std::vector<double> s, rho, e, h, db, w;  // per unit, for the current row
};

}  // namespace

// Compiled for AVX2 and the baseline as ExpBatch is (no FMA: the same numbers).
__attribute__((target_clones("avx2", "default"))) void WaveletNetwork::EvaluateBatch(
    const double* theta, const double* x, Eigen::Index stride, int rows, double* f,
    double* dtheta) const {
  const int q = projection_.dim(), n_units = units(), ns = std::min(scaling_units_, n_units);
  UGV_DEMAND(q <= 256);
  UnitRows u(theta, q, n_units);
  const double qd = static_cast<double>(q);
  double xq[256];
  for (int t = 0; t < rows; ++t) {
    Project(x + t * stride, xq);
    double y = theta[0];
    for (int i = 0; i < q; ++i) y += xq[i] * theta[1 + i];
    std::fill(u.s.begin(), u.s.end(), 0.0);
    for (int i = 0; i < q; ++i) {
      const double xi = xq[i];
      const double* ci = u.c.data() + static_cast<std::size_t>(i) * u.n;
      for (int k = 0; k < n_units; ++k) {
        const double v = xi - ci[k];
        u.s[k] += v * v;
      }
    }
    for (int k = 0; k < n_units; ++k) {
      u.rho[k] = u.b2[k] * u.s[k];
      u.e[k] = -0.5 * u.rho[k];
    }
    ExpBatch(u.e.data(), u.e.data(), n_units);
    for (int k = 0; k < ns; ++k) u.h[k] = u.e[k];
    for (int k = ns; k < n_units; ++k) u.h[k] = (qd - u.rho[k]) * u.e[k];
    for (int k = 0; k < n_units; ++k) y += u.a[k] * u.h[k];
    f[t] = y;
    if (!dtheta) continue;
    // g = dF/drho; d[1] = dF/db, w (xq - c) = dF/dc as in Evaluate.
    for (int k = 0; k < ns; ++k) u.w[k] = u.a[k] * (-0.5 * u.e[k]);
    for (int k = ns; k < n_units; ++k) u.w[k] = u.a[k] * (-0.5 * u.e[k] * (2.0 + qd - u.rho[k]));
    for (int k = 0; k < n_units; ++k) {
      const double g = u.w[k];
      u.db[k] = g * 2.0 * u.b[k] * u.s[k];
      u.w[k] = -2.0 * g * u.b[k] * u.b[k];
    }
    double* d = dtheta + static_cast<std::ptrdiff_t>(t) * num_parameters();
    d[0] = 1.0;
    for (int i = 0; i < q; ++i) d[1 + i] = xq[i];
    for (int k = 0; k < n_units; ++k) {
      double* dk = d + 1 + q + k * (2 + q);
      dk[0] = u.h[k];
      dk[1] = u.db[k];
      for (int i = 0; i < q; ++i)
        dk[2 + i] = u.w[k] * (xq[i] - u.c[static_cast<std::size_t>(i) * u.n + k]);
    }
  }
}

// After EvaluateBatch's definition: clang refuses a function that becomes
// multiversioned (target_clones) after its first use.
void WaveletNetwork::EvaluateRows(const double* theta, const double* x, Eigen::Index stride,
                                  int rows, double* f, double* dtheta) const {
  EvaluateBatch(theta, x, stride, rows, f, dtheta);
}

nlohmann::json WaveletNetwork::ToJson() const {
  nlohmann::json j = ProjectionJson();
  j["type"] = "wavenet";
  const int q = projection_.dim();
  j["offset"] = theta_[0];
  j["linear"] = ugv::ToJson(Eigen::VectorXd(theta_.segment(1, q)));
  auto units_json = [&](int first, int count) {
    nlohmann::json arr = nlohmann::json::array();
    for (int k = first; k < first + count; ++k) {
      const Eigen::Index base = 1 + q + k * unit_size();
      arr.push_back({{"coefficient", theta_[base]},
                     {"dilation", theta_[base + 1]},
                     {"translation", ugv::ToJson(Eigen::VectorXd(theta_.segment(base + 2, q)))}});
    }
    return arr;
  };
  j["scaling"] = units_json(0, scaling_units_);
  j["wavelets"] = units_json(scaling_units_, wavelet_units_);
  return j;
}

std::unique_ptr<WaveletNetwork> WaveletNetwork::FromJson(const nlohmann::json& j,
                                                         const std::string& where) {
  RegressorProjection p = ProjectionFromJson(j, where);
  const int q = p.dim();
  const auto& scaling = JsonField(j, "scaling", where);
  const auto& wavelets = JsonField(j, "wavelets", where);
  if (!scaling.is_array() || !wavelets.is_array())
    throw InputError(fmt::format("{}: 'scaling' and 'wavelets' must be arrays of units", where));
  const int ns = static_cast<int>(scaling.size()), nw = static_cast<int>(wavelets.size());
  Eigen::VectorXd theta(ParameterCount(q, ns + nw));
  theta[0] = JsonNumber(j, "offset", where);
  theta.segment(1, q) = JsonVector(JsonField(j, "linear", where), where + ".linear", q);
  Eigen::Index at = 1 + q;
  for (const auto* group : {&scaling, &wavelets}) {
    const std::string name = group == &scaling ? "scaling" : "wavelets";
    for (std::size_t k = 0; k < group->size(); ++k) {
      const std::string w = fmt::format("{}.{}[{}]", where, name, k);
      theta[at] = JsonNumber((*group)[k], "coefficient", w);
      theta[at + 1] = JsonNumber((*group)[k], "dilation", w);
      theta.segment(at + 2, q) =
          JsonVector(JsonField((*group)[k], "translation", w), w + ".translation", q);
      at += 2 + q;
    }
  }
  return std::make_unique<WaveletNetwork>(std::move(p), ns, nw, std::move(theta));
}

namespace {

/// Mexican-hat wavelets and radial scaling functions on a dyadic lattice.
class WaveletUnits final : public NetworkUnits {
 public:
  /// Dyadic lattice (Zhang 1997): at level j the projected data box is cut
  /// into 2^j cells per axis; every lattice node that is the nearest node of
  /// at least `min_count` data points becomes a candidate centre, with
  /// dilation sqrt(q) 2^j / w so the wavelet's main lobe spans about one cell.
  /// Scaling functions are added at the two coarsest levels, as in
  /// idWaveletNetwork. Deterministic: `rng` is not used.
  std::vector<CandidateUnit> Candidates(const ProjectedRegressors& XQ, int max_candidates,
                                        Rng&) const override {
    const int q = static_cast<int>(XQ.cols());
    const Eigen::RowVectorXd lo = XQ.colwise().minCoeff(), hi = XQ.colwise().maxCoeff();
    const Eigen::RowVectorXd width = (hi - lo).cwiseMax(1e-12);
    const double w_mean = width.mean();
    const int min_count = std::max(3, static_cast<int>(XQ.rows() / 4000));
    const int per_level = std::max(50, max_candidates / 4);
    std::vector<CandidateUnit> out;
    for (int level = 0; level <= 8 && static_cast<int>(out.size()) < max_candidates; ++level) {
      const double cells = std::ldexp(1.0, level);
      std::map<std::vector<int>, int> count;
      std::vector<int> key(static_cast<std::size_t>(q));
      for (Eigen::Index r = 0; r < XQ.rows(); ++r) {
        for (int i = 0; i < q; ++i)
          key[static_cast<std::size_t>(i)] =
              static_cast<int>(std::lround((XQ(r, i) - lo(i)) / width(i) * cells));
        ++count[key];
      }
      std::vector<std::pair<int, std::vector<int>>> nodes;
      for (const auto& [k, n] : count)
        if (n >= min_count) nodes.emplace_back(n, k);
      // Most populated first; ties by node index, so the order is deterministic.
      std::stable_sort(nodes.begin(), nodes.end(),
                       [](const auto& a, const auto& b) { return a.first > b.first; });
      const double dilation = std::sqrt(static_cast<double>(q)) * cells / w_mean;
      int added = 0;
      for (const auto& node : nodes) {
        if (added >= per_level || static_cast<int>(out.size()) >= max_candidates) break;
        Eigen::VectorXd c(q);
        for (int i = 0; i < q; ++i)
          c(i) = lo(i) + width(i) * node.second[static_cast<std::size_t>(i)] / cells;
        out.push_back({false, dilation, c});
        ++added;
        if (level <= 1 && static_cast<int>(out.size()) < max_candidates) {
          out.push_back({true, dilation / 2.0, c});
          ++added;
        }
      }
    }
    return out;
  }

  double Value(const CandidateUnit& c, const double* xq, int q) const override {
    double s = 0.0;
    for (int i = 0; i < q; ++i) {
      const double v = xq[i] - c.vec[i];
      s += v * v;
    }
    const double rho = c.scalar * c.scalar * s;
    const double e = std::exp(-0.5 * rho);
    return c.scaling ? e : (q - rho) * e;
  }

  std::unique_ptr<Nonlinearity> Make(RegressorProjection p, int first_group, int units,
                                     Eigen::VectorXd theta) const override {
    return std::make_unique<WaveletNetwork>(std::move(p), first_group, units - first_group,
                                            std::move(theta));
  }
};

class WaveletKind final : public NonlinearityKind {
 public:
  std::string name() const override { return "wavenet"; }
  std::string summary() const override {
    return "wavelet network (MATLAB's idWaveletNetwork): wavelets and scaling functions";
  }
  std::unique_ptr<Nonlinearity> FromJson(const nlohmann::json& j,
                                         const std::string& where) const override {
    return WaveletNetwork::FromJson(j, where);
  }
  OutputFit Fit(const OutputFitProblem& p) const override {
    return FitNetworkOutput(p, &units_, true);
  }
  Eigen::Index ParameterCount(int regressors, int units) const override {
    return WaveletNetwork::ParameterCount(regressors, std::max(units, 0));
  }
  bool has_units() const override { return true; }

 private:
  WaveletUnits units_;
};

}  // namespace

const NonlinearityKind& WaveletNetworkKind() {
  static const WaveletKind kind;
  return kind;
}

}  // namespace ugv
