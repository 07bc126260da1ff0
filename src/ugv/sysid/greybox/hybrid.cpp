#include "ugv/sysid/greybox/hybrid.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <limits>

#include "ugv/core/error.h"
#include "ugv/core/rng.h"
#include "ugv/sysid/greybox/greybox_fit.h"

namespace ugv {
namespace {

constexpr std::string_view kSuffix = "+residual";

/// Where each group of the network's parameters starts in the parameter list.
struct Layout {
  int nx = 0, nu = 0, units = 0;
  int x_centre = 0, x_scale = 0, u_centre = 0, u_scale = 0, rate = 0, w1 = 0, b1 = 0, w2 = 0;
  int end = 0;
  Layout() = default;
  Layout(int base_params, int nx_, int nu_, int units_) : nx(nx_), nu(nu_), units(units_) {
    x_centre = base_params;
    x_scale = x_centre + nx;
    u_centre = x_scale + nx;
    u_scale = u_centre + nu;
    rate = u_scale + nu;
    w1 = rate + nx;
    b1 = w1 + units * (nx + nu);
    w2 = b1 + units;
    end = w2 + nx * units;
  }
};

class Hybrid final : public GreyboxStructure {
 public:
  Hybrid(std::shared_ptr<const GreyboxStructure> base, int units)
      : base_(std::move(base)),
        base_params_(base_->parameters()),
        states_(base_->states()),
        layout_(static_cast<int>(base_params_.size()), static_cast<int>(states_.size()),
                static_cast<int>(base_->inputs().size()), units) {}

  const std::shared_ptr<const GreyboxStructure>& base() const { return base_; }
  int units() const { return layout_.units; }

  std::string name() const override { return HybridName(base_->name(), layout_.units); }
  std::string summary() const override {
    return fmt::format("{} plus a residual network of {} tanh units in its state derivative",
                       base_->name(), layout_.units);
  }
  std::vector<Channel> inputs() const override { return base_->inputs(); }
  std::vector<Channel> outputs() const override { return base_->outputs(); }
  std::vector<GreyboxState> states() const override { return states_; }
  std::vector<GreyboxParameter> parameters() const override;
  int DefaultSubsteps(double ts_s) const override { return base_->DefaultSubsteps(ts_s); }
  bool output_averaged() const override { return base_->output_averaged(); }
  void InitialState(const double* y0, const double* u0, const double* p,
                    double* x0) const override {
    base_->InitialState(y0, u0, p, x0);
  }
  void Derivative(const double* x, const double* u, const double* p, double* dx) const override {
    base_->Derivative(x, u, p, dx);
    AddResidual(x, u, p, dx);
  }
  void Derivative(const GreyboxJet* x, const double* u, const GreyboxJet* p,
                  GreyboxJet* dx) const override {
    base_->Derivative(x, u, p, dx);
    AddResidual(x, u, p, dx);
  }
  void Output(const double* x, const double* u, const double* p, double* y) const override {
    base_->Output(x, u, p, y);
  }
  void Output(const GreyboxJet* x, const double* u, const GreyboxJet* p,
              GreyboxJet* y) const override {
    base_->Output(x, u, p, y);
  }

 private:
  // dx += R W2 tanh(W1 z + b1), z the scaled states and inputs.
  template <typename T>
  void AddResidual(const T* x, const double* u, const T* p, T* dx) const {
    using std::tanh;
    const Layout& l = layout_;
    const int nz = l.nx + l.nu;
    std::array<T, 2 * kGreyboxMaxStates> z;
    std::array<T, kGreyboxMaxStates> acc;
    for (int k = 0; k < l.nx; ++k) {
      z[static_cast<std::size_t>(k)] = (x[k] - p[l.x_centre + k]) / p[l.x_scale + k];
      acc[static_cast<std::size_t>(k)] = T(0.0);
    }
    for (int j = 0; j < l.nu; ++j)
      z[static_cast<std::size_t>(l.nx + j)] = (u[j] - p[l.u_centre + j]) / p[l.u_scale + j];
    for (int h = 0; h < l.units; ++h) {
      T a = p[l.b1 + h];
      for (int k = 0; k < nz; ++k) a += p[l.w1 + h * nz + k] * z[static_cast<std::size_t>(k)];
      const T t = tanh(a);
      for (int i = 0; i < l.nx; ++i)
        acc[static_cast<std::size_t>(i)] += p[l.w2 + i * l.units + h] * t;
    }
    for (int i = 0; i < l.nx; ++i) dx[i] += p[l.rate + i] * acc[static_cast<std::size_t>(i)];
  }

  std::shared_ptr<const GreyboxStructure> base_;
  std::vector<GreyboxParameter> base_params_;
  std::vector<GreyboxState> states_;
  Layout layout_;
};

namespace {

// A normalisation of the network's input or output, taken from the data: fixed.
GreyboxParameter FromData(std::string name, std::string unit, double value, double lower,
                          std::string description) {
  return {std::move(name),
          std::move(unit),
          value,
          lower,
          std::numeric_limits<double>::infinity(),
          true,
          std::move(description)};
}

// A weight or bias of the residual network: free, unbounded, from 0.
GreyboxParameter Weight(std::string name, std::string description) {
  const double inf = std::numeric_limits<double>::infinity();
  return {std::move(name), "-", 0.0, -inf, inf, false, std::move(description)};
}

}  // namespace

std::vector<GreyboxParameter> Hybrid::parameters() const {
  const Layout& l = layout_;
  const double inf = std::numeric_limits<double>::infinity();
  const auto in = base_->inputs();
  std::vector<GreyboxParameter> p = base_params_;
  p.resize(static_cast<std::size_t>(l.end));
  auto at = [&](int k) -> GreyboxParameter& { return p[static_cast<std::size_t>(k)]; };
  for (int i = 0; i < l.nx; ++i) {
    const GreyboxState& s = states_[static_cast<std::size_t>(i)];
    const double scale = s.scale > 0.0 ? s.scale : 1.0;
    at(l.x_centre + i) =
        FromData(fmt::format("residual_x_centre_{}", i), s.unit, 0.0, -inf,
                 "c_x of state " + s.name + " in the network's input (from the data)");
    at(l.x_scale + i) =
        FromData(fmt::format("residual_x_scale_{}", i), s.unit, scale, 1e-12,
                 "s_x of state " + s.name + " in the network's input (from the data)");
    at(l.rate + i) =
        FromData(fmt::format("residual_rate_scale_{}", i), s.unit + "/s", scale, 1e-12,
                 "r: the network's output unit for d" + s.name + "/dt (from the data)");
  }
  for (int j = 0; j < l.nu; ++j) {
    const Channel& c = in[static_cast<std::size_t>(j)];
    at(l.u_centre + j) =
        FromData(fmt::format("residual_u_centre_{}", j), c.unit, 0.0, -inf,
                 "c_u of input " + c.name + " in the network's input (from the data)");
    at(l.u_scale + j) =
        FromData(fmt::format("residual_u_scale_{}", j), c.unit, 1.0, 1e-12,
                 "s_u of input " + c.name + " in the network's input (from the data)");
  }
  const int nz = l.nx + l.nu;
  for (int h = 0; h < l.units; ++h) {
    const std::string unit = "hidden unit " + std::to_string(h);
    for (int k = 0; k < nz; ++k)
      at(l.w1 + h * nz + k) =
          Weight(fmt::format("residual_w1_{}_{}", h, k), "input weight of " + unit);
    at(l.b1 + h) = Weight(fmt::format("residual_b1_{}", h), "bias of " + unit);
    for (int i = 0; i < l.nx; ++i)
      at(l.w2 + i * l.units + h) = Weight(fmt::format("residual_w2_{}_{}", i, h),
                                          "output weight of " + unit + " into d" +
                                              states_[static_cast<std::size_t>(i)].name + "/dt");
  }
  return p;
}

const Hybrid* AsHybrid(const GreyboxStructure& s) { return dynamic_cast<const Hybrid*>(&s); }

const Hybrid& HybridOf(const GreyboxModel& m) {
  const Hybrid* h = AsHybrid(m.structure());
  if (!h)
    throw InputError(
        fmt::format("grey-box {}: not a hybrid (no residual network)", m.structure().name()));
  return *h;
}

Layout LayoutOf(const GreyboxModel& m) {
  const Hybrid& h = HybridOf(m);
  return Layout(static_cast<int>(h.base()->parameters().size()), m.nx(), m.nu(), h.units());
}

}  // namespace

std::shared_ptr<const GreyboxStructure> HybridStructure(
    std::shared_ptr<const GreyboxStructure> base, int units, const std::string& where) {
  UGV_DEMAND(base != nullptr);
  if (units < 1 || units > kHybridMaxUnits)
    throw InputError(fmt::format("{}: the residual network needs 1 .. {} hidden units (got {})",
                                 where, kHybridMaxUnits, units));
  if (AsHybrid(*base))
    throw InputError(fmt::format("{}: {} already has a residual network", where, base->name()));
  for (const GreyboxParameter& p : base->parameters())
    if (p.name.rfind("residual_", 0) == 0)
      throw InputError(
          fmt::format("{}: {} has a parameter {}: the names residual_* are the network's", where,
                      base->name(), p.name));
  return std::make_shared<const Hybrid>(std::move(base), units);
}

std::string HybridName(const std::string& base, int units) {
  return fmt::format("{}{}{}", base, kSuffix, units);
}

bool ParseHybridName(std::string_view name, std::string* base, int* units) {
  const auto at = name.rfind(kSuffix);
  if (at == std::string_view::npos || at == 0) return false;
  const std::string_view digits = name.substr(at + kSuffix.size());
  int n = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), n);
  if (digits.empty() || ec != std::errc() || end != digits.data() + digits.size()) return false;
  *base = std::string(name.substr(0, at));
  *units = n;
  return true;
}

std::shared_ptr<const GreyboxStructure> HybridBase(const GreyboxStructure& s) {
  const Hybrid* h = AsHybrid(s);
  return h ? h->base() : nullptr;
}

int HybridUnits(const GreyboxStructure& s) {
  const Hybrid* h = AsHybrid(s);
  return h ? h->units() : 0;
}

bool IsResidualWeight(const std::string& name) {
  return name.rfind("residual_w1_", 0) == 0 || name.rfind("residual_b1_", 0) == 0 ||
         name.rfind("residual_w2_", 0) == 0;
}

void SetHybridScales(GreyboxModel& model, const Dataset& data) {
  const Layout l = LayoutOf(model);
  GreyboxModel base = HybridBaseModel(model);
  const Eigen::VectorXd p = base.values();
  const int nx = l.nx, nu = l.nu;
  Eigen::ArrayXd sx = Eigen::ArrayXd::Zero(nx), sxx = sx, sff = sx;
  Eigen::ArrayXd su = Eigen::ArrayXd::Zero(nu), suu = su;
  double n = 0.0;
  std::array<double, kGreyboxMaxStates> x{}, dx{}, u{};
  for (const Experiment& e : data.experiments()) {
    Eigen::VectorXd x0 = base.FitStartState(e);
    for (int i = 0; i < nx; ++i) x[static_cast<std::size_t>(i)] = x0[i];
    for (Eigen::Index t = 0; t < e.samples(); ++t) {
      for (int j = 0; j < nu; ++j) u[static_cast<std::size_t>(j)] = e.u(t, j);
      base.structure().Derivative(x.data(), u.data(), p.data(), dx.data());
      for (int i = 0; i < nx; ++i) {
        const auto k = static_cast<std::size_t>(i);
        sx[i] += x[k];
        sxx[i] += x[k] * x[k];
        sff[i] += dx[k] * dx[k];
      }
      for (int j = 0; j < nu; ++j) {
        su[j] += u[static_cast<std::size_t>(j)];
        suu[j] += u[static_cast<std::size_t>(j)] * u[static_cast<std::size_t>(j)];
      }
      n += 1.0;
      GreyboxAdvance(base.structure(), nx, base.ny(), base.substeps(), base.sample_time_s(),
                     x.data(), u.data(), p.data(), x.data(), static_cast<double*>(nullptr));
    }
  }
  if (!(sx.allFinite() && sxx.allFinite() && sff.allFinite()) || n == 0.0)
    throw InputError(fmt::format("grey-box {}: the grey box's free run is not finite",
                                 model.structure().name()));
  auto& q = model.mutable_parameters();
  const auto states = model.structure().states();
  for (int i = 0; i < nx; ++i) {
    const double mean = sx[i] / n, sd = std::sqrt(std::max(0.0, sxx[i] / n - mean * mean));
    const double fallback = states[static_cast<std::size_t>(i)].scale > 0.0
                                ? states[static_cast<std::size_t>(i)].scale
                                : 1.0;
    const double scale = sd > 1e-9 * fallback ? sd : fallback;
    const double rate = std::sqrt(sff[i] / n);
    q[static_cast<std::size_t>(l.x_centre + i)].value = mean;
    q[static_cast<std::size_t>(l.x_scale + i)].value = scale;
    q[static_cast<std::size_t>(l.rate + i)].value =
        rate > 1e-9 * scale / model.sample_time_s() ? rate : scale / model.sample_time_s();
  }
  for (int j = 0; j < nu; ++j) {
    const double mean = su[j] / n, sd = std::sqrt(std::max(0.0, suu[j] / n - mean * mean));
    q[static_cast<std::size_t>(l.u_centre + j)].value = mean;
    q[static_cast<std::size_t>(l.u_scale + j)].value = sd > 0.0 ? sd : 1.0;
  }
}

void InitialiseHybridWeights(GreyboxModel& model, std::uint64_t seed) {
  const Layout l = LayoutOf(model);
  const int nz = l.nx + l.nu;
  Rng rng(seed);
  auto& q = model.mutable_parameters();
  const double spread = 1.0 / std::sqrt(static_cast<double>(nz));
  for (int h = 0; h < l.units; ++h) {
    for (int k = 0; k < nz; ++k)
      q[static_cast<std::size_t>(l.w1 + h * nz + k)].value = spread * rng.Normal();
    q[static_cast<std::size_t>(l.b1 + h)].value = rng.Normal();
  }
  for (int k = l.w2; k < l.end; ++k) q[static_cast<std::size_t>(k)].value = 0.0;
}

GreyboxModel HybridBaseModel(const GreyboxModel& hybrid) {
  const Hybrid& h = HybridOf(hybrid);
  GreyboxModel base(h.base(), hybrid.sample_time_s(), hybrid.inputs(), hybrid.outputs(),
                    hybrid.substeps());
  for (std::size_t k = 0; k < base.parameters().size(); ++k)
    base.mutable_parameters()[k] = hybrid.parameters()[k];
  base.set_initial_states(hybrid.initial_states());
  base.set_fixed_initial_state(hybrid.fixed_initial_state());
  base.mutable_estimate() = hybrid.estimate();
  std::vector<double>& sd = base.mutable_estimate().std_dev;
  if (!sd.empty()) sd.resize(base.parameters().size(), std::numeric_limits<double>::quiet_NaN());
  return base;
}

double GreyboxResidualVariance(const GreyboxModel& model, const Dataset& data) {
  GreyboxModel m = model;
  if (AsHybrid(m.structure())) {
    const Layout l = LayoutOf(m);
    for (int k = l.w2; k < l.end; ++k)
      m.mutable_parameters()[static_cast<std::size_t>(k)].value = 0.0;
  }
  const Eigen::VectorXd r = GreyboxResiduals(m, data);
  return r.size() > 0 ? r.squaredNorm() / static_cast<double>(r.size()) : 0.0;
}

std::vector<double> HybridPenalty(const GreyboxModel& model, double weight) {
  std::vector<double> out;
  for (const GreyboxParameter& p : model.parameters())
    out.push_back(IsResidualWeight(p.name) ? weight : 0.0);
  return out;
}

}  // namespace ugv
