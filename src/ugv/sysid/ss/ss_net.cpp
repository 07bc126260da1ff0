#include "ugv/sysid/ss/ss_net.h"

#include <cmath>

#include "ugv/core/error.h"
#include "ugv/core/rng.h"

namespace ugv {

// ---- parameter blocks

const std::vector<std::pair<const char*, SsParameters::Matrix>>& SsParameters::Matrices() {
  using P = SsParameters;
  static const std::vector<std::pair<const char*, Matrix>> m = {
      {"A", &P::A},   {"B", &P::B},   {"V", &P::V}, {"Wx", &P::Wx}, {"Wu", &P::Wu}, {"C", &P::C},
      {"Hv", &P::Hv}, {"Hx", &P::Hx}, {"E", &P::E}, {"Ev", &P::Ev}, {"Ew", &P::Ew}};
  return m;
}

const std::vector<std::pair<const char*, SsParameters::Vector>>& SsParameters::Vectors() {
  using P = SsParameters;
  static const std::vector<std::pair<const char*, Vector>> v = {
      {"c", &P::c}, {"b", &P::b}, {"d", &P::d}, {"hb", &P::hb}, {"e0", &P::e0}, {"eb", &P::eb}};
  return v;
}

SsParameters SsParameters::ZerosLike() const {
  SsParameters z;
  for (const auto& [name, m] : Matrices())
    z.*m = Eigen::MatrixXd::Zero((this->*m).rows(), (this->*m).cols());
  for (const auto& [name, v] : Vectors()) z.*v = Eigen::VectorXd::Zero((this->*v).size());
  return z;
}

int SsParameters::size() const {
  Eigen::Index n = 0;
  for (const auto& [name, m] : Matrices()) n += (this->*m).size();
  for (const auto& [name, v] : Vectors()) n += (this->*v).size();
  return static_cast<int>(n);
}

Eigen::VectorXd SsParameters::Flatten() const {
  Eigen::VectorXd out(size());
  Eigen::Index at = 0;
  for (const auto& [name, m] : Matrices()) {
    const Eigen::MatrixXd& block = this->*m;
    out.segment(at, block.size()) = Eigen::Map<const Eigen::VectorXd>(block.data(), block.size());
    at += block.size();
  }
  for (const auto& [name, v] : Vectors()) {
    out.segment(at, (this->*v).size()) = this->*v;
    at += (this->*v).size();
  }
  return out;
}

void SsParameters::Unflatten(const Eigen::VectorXd& in) {
  if (in.size() != size()) throw std::logic_error("SsParameters::Unflatten: wrong size");
  Eigen::Index at = 0;
  for (const auto& [name, m] : Matrices()) {
    Eigen::MatrixXd& block = this->*m;
    Eigen::Map<Eigen::VectorXd>(block.data(), block.size()) = in.segment(at, block.size());
    at += block.size();
  }
  for (const auto& [name, v] : Vectors()) {
    (this->*v) = in.segment(at, (this->*v).size());
    at += (this->*v).size();
  }
}

// ---- construction

namespace {

Eigen::MatrixXd Draw(Rng& rng, Eigen::Index rows, Eigen::Index cols, double sd) {
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = sd * rng.Normal();
  return m;
}

/// Assigns the position and velocity states of the outputs that are
/// positions: the first 2 p states, in output order.
void AssignPositionStates(SsShape& s) {
  s.position_state.assign(static_cast<std::size_t>(s.ny), -1);
  s.velocity_state.assign(static_cast<std::size_t>(s.ny), -1);
  int next = 0;
  for (int j = 0; j < s.ny; ++j) {
    if (j >= static_cast<int>(s.priors.position.size()) || !s.priors.position[j]) continue;
    s.position_state[j] = next++;
    s.velocity_state[j] = next++;
  }
  if (next > s.nx)
    throw InputError("neural state space: " + std::to_string(next / 2) +
                     " position outputs need at least " + std::to_string(next) + " states, not " +
                     std::to_string(s.nx));
}

void CheckShape(const SsShape& s) {
  if (s.nx < 1 || s.nu < 1 || s.ny < 1 || s.hidden < 0 || s.output_hidden < 0 ||
      s.encoder_hidden < 0 || s.window < 1 || !(s.step > 0.0) || !std::isfinite(s.step))
    throw InputError("neural state space: invalid shape");
}

}  // namespace

SsNet::SsNet(SsShape shape, unsigned long long seed) : shape_(std::move(shape)) {
  CheckShape(shape_);
  AssignPositionStates(shape_);
  Rng rng(seed);
  const int nx = shape_.nx, nu = shape_.nu, ny = shape_.ny, h = shape_.hidden;
  const int ho = shape_.output_hidden, he = shape_.encoder_hidden, nz = shape_.encoder_inputs();
  auto inv = [](int n) { return 1.0 / std::sqrt(static_cast<double>(std::max(n, 1))); };
  p_.A = -0.5 * Eigen::MatrixXd::Identity(nx, nx);
  p_.B = Draw(rng, nx, nu, inv(nu));
  p_.c = Eigen::VectorXd::Zero(nx);
  p_.Wx = Draw(rng, h, nx, inv(nx + nu));
  p_.Wu = Draw(rng, h, nu, inv(nx + nu));
  p_.b = Draw(rng, h, 1, 0.1);
  p_.V = Draw(rng, nx, h, 0.1 * inv(h));
  p_.C = Draw(rng, ny, nx, inv(nx));
  p_.d = Eigen::VectorXd::Zero(ny);
  p_.Hx = Draw(rng, ho, nx, inv(nx));
  p_.hb = Draw(rng, ho, 1, 0.1);
  p_.Hv = Draw(rng, ny, ho, 0.1 * inv(ho));
  p_.e0 = Eigen::VectorXd::Zero(nx);
  p_.E = Draw(rng, nx, nz, inv(nz));
  p_.Ew = Draw(rng, he, nz, inv(nz));
  p_.eb = Draw(rng, he, 1, 0.1);
  p_.Ev = Draw(rng, nx, he, 0.1 * inv(he));
  BuildMask();
  ApplyPriors();
}

SsNet::SsNet(SsShape shape, SsParameters p) : shape_(std::move(shape)), p_(std::move(p)) {
  CheckShape(shape_);
  AssignPositionStates(shape_);
  BuildMask();
  ApplyPriors();
}

void SsNet::BuildMask() {
  mask_ = p_.ZerosLike();
  for (const auto& [name, m] : SsParameters::Matrices()) (mask_.*m).setOnes();
  for (const auto& [name, v] : SsParameters::Vectors()) (mask_.*v).setOnes();
  for (int j = 0; j < shape_.ny; ++j) {
    const int p = shape_.position_state[j];
    if (p < 0) continue;
    // dx_p/dt = x_v: row p of f is fixed; nothing depends on x_p but y_j.
    mask_.A.row(p).setZero(), mask_.B.row(p).setZero(), mask_.c(p) = 0.0;
    mask_.V.row(p).setZero();
    mask_.A.col(p).setZero(), mask_.Wx.col(p).setZero();
    mask_.C.row(j).setZero(), mask_.d(j) = 0.0, mask_.Hv.row(j).setZero();
    mask_.C.col(p).setZero(), mask_.Hx.col(p).setZero();
  }
}

void SsNet::ApplyPriors() {
  // Masked entries take their structural values: zero, but for dp/dt = v and y = x_p.
  for (const auto& [name, m] : SsParameters::Matrices()) (p_.*m) = (p_.*m).cwiseProduct(mask_.*m);
  for (const auto& [name, v] : SsParameters::Vectors()) (p_.*v) = (p_.*v).cwiseProduct(mask_.*v);
  for (int j = 0; j < shape_.ny; ++j) {
    const int p = shape_.position_state[j];
    if (p < 0) continue;
    const auto& gains = shape_.priors.velocity_gain;
    p_.A(p, shape_.velocity_state[j]) =
        j < static_cast<int>(gains.size()) ? gains[static_cast<std::size_t>(j)] : 1.0;
    p_.C(j, p) = 1.0;
  }
}

int SsNet::num_free() const {
  int n = 0;
  for (const auto& [name, m] : SsParameters::Matrices())
    n += static_cast<int>((mask_.*m).sum() + 0.5);
  for (const auto& [name, v] : SsParameters::Vectors())
    n += static_cast<int>((mask_.*v).sum() + 0.5);
  return n;
}

// ---- forward

namespace {

/// tanh by Eigen's vectorised exp (libm's tanh is several times slower):
/// 1 - 2 / (exp(2 x) + 1), exact to about 1e-16 absolute, +-1 at the ends.
void TanhInPlace(Eigen::MatrixXd& m) { m = 1.0 - 2.0 / ((2.0 * m.array()).exp() + 1.0); }

}  // namespace

void SsNet::EncoderInputAt(const Eigen::MatrixXd& yn, const Eigen::MatrixXd& un, Eigen::Index k,
                           Eigen::Ref<Eigen::VectorXd> z,
                           Eigen::Ref<Eigen::VectorXd> anchor) const {
  const int ny = shape_.ny, nu = shape_.nu, w = shape_.window;
  anchor.setZero();
  for (int j = 0; j < ny; ++j)
    if (shape_.position_state[j] >= 0) anchor(shape_.position_state[j]) = yn(k - 1, j);
  for (int i = 0; i < w; ++i) {
    const Eigen::Index r = k - w + i;
    for (int j = 0; j < ny; ++j) {
      const int p = shape_.position_state[j];
      z(i * (ny + nu) + j) = p >= 0 ? yn(r, j) - yn(k - 1, j) : yn(r, j);
    }
    for (int j = 0; j < nu; ++j) z(i * (ny + nu) + ny + j) = un(r, j);
  }
}

Eigen::MatrixXd SsNet::Encode(const Eigen::MatrixXd& z, const Eigen::MatrixXd& anchor,
                              SsTape* tape) const {
  Eigen::MatrixXd t = (p_.Ew * z).colwise() + p_.eb;
  TanhInPlace(t);
  Eigen::MatrixXd x = ((p_.E * z + p_.Ev * t).colwise() + p_.e0) + anchor;
  if (tape) tape->z = z, tape->enc_tanh = std::move(t);
  return x;
}

Eigen::MatrixXd SsNet::F(const Eigen::MatrixXd& x, const Eigen::MatrixXd& u,
                         Eigen::MatrixXd* t_out) const {
  Eigen::MatrixXd t = (p_.Wx * x + p_.Wu * u).colwise() + p_.b;
  TanhInPlace(t);
  Eigen::MatrixXd f = (p_.A * x + p_.B * u + p_.V * t).colwise() + p_.c;
  if (t_out) *t_out = std::move(t);
  return f;
}

Eigen::MatrixXd SsNet::Advance(const Eigen::MatrixXd& x, const Eigen::MatrixXd& u,
                               SsTape* tape) const {
  const double a = shape_.step;
  Eigen::MatrixXd t;
  auto stage = [&](const Eigen::MatrixXd& xs) {
    Eigen::MatrixXd k = F(xs, u, tape ? &t : nullptr);
    if (tape) tape->stage_x.push_back(xs), tape->stage_tanh.push_back(std::move(t));
    return k;
  };
  if (shape_.time == SsTime::kDiscrete) return x + a * stage(x);
  const Eigen::MatrixXd k1 = stage(x);
  const Eigen::MatrixXd k2 = stage(x + (0.5 * a) * k1);
  const Eigen::MatrixXd k3 = stage(x + (0.5 * a) * k2);
  const Eigen::MatrixXd k4 = stage(x + a * k3);
  return x + (a / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

Eigen::MatrixXd SsNet::Output(const Eigen::MatrixXd& x, SsTape* tape) const {
  Eigen::MatrixXd t = (p_.Hx * x).colwise() + p_.hb;
  TanhInPlace(t);
  Eigen::MatrixXd y = (p_.C * x + p_.Hv * t).colwise() + p_.d;
  if (tape) tape->out_x.push_back(x), tape->out_tanh.push_back(std::move(t));
  return y;
}

// ---- backward

namespace {

/// d/dpre of tanh, given t = tanh(pre) and the gradient w.r.t. t.
Eigen::MatrixXd TanhBackward(const Eigen::MatrixXd& t, const Eigen::MatrixXd& dt) {
  return (dt.array() * (1.0 - t.array().square())).matrix();
}

}  // namespace

Eigen::MatrixXd SsNet::FBackward(const Eigen::MatrixXd& x, const Eigen::MatrixXd& t,
                                 const Eigen::MatrixXd& u, const Eigen::MatrixXd& df,
                                 SsParameters* g) const {
  g->A.noalias() += df * x.transpose();
  g->B.noalias() += df * u.transpose();
  g->c += df.rowwise().sum();
  g->V.noalias() += df * t.transpose();
  const Eigen::MatrixXd dpre = TanhBackward(t, p_.V.transpose() * df);
  g->Wx.noalias() += dpre * x.transpose();
  g->Wu.noalias() += dpre * u.transpose();
  g->b += dpre.rowwise().sum();
  return p_.A.transpose() * df + p_.Wx.transpose() * dpre;
}

Eigen::MatrixXd SsNet::AdvanceBackward(const SsTape& tape, std::size_t step,
                                       const Eigen::MatrixXd& u, const Eigen::MatrixXd& dxn,
                                       SsParameters* g) const {
  const double a = shape_.step;
  if (shape_.time == SsTime::kDiscrete)
    return dxn + FBackward(tape.stage_x[step], tape.stage_tanh[step], u, a * dxn, g);
  const std::size_t s = 4 * step;
  auto back = [&](std::size_t i, const Eigen::MatrixXd& dk) {
    return FBackward(tape.stage_x[s + i], tape.stage_tanh[s + i], u, dk, g);
  };
  Eigen::MatrixXd dx = dxn;
  Eigen::MatrixXd dk3 = (a / 3.0) * dxn, dk2 = dk3, dk1 = (a / 6.0) * dxn;
  const Eigen::MatrixXd d4 = back(3, (a / 6.0) * dxn);
  dx += d4, dk3 += a * d4;
  const Eigen::MatrixXd d3 = back(2, dk3);
  dx += d3, dk2 += (0.5 * a) * d3;
  const Eigen::MatrixXd d2 = back(1, dk2);
  dx += d2, dk1 += (0.5 * a) * d2;
  dx += back(0, dk1);
  return dx;
}

Eigen::MatrixXd SsNet::OutputBackward(const SsTape& tape, std::size_t step,
                                      const Eigen::MatrixXd& dy, SsParameters* g) const {
  const Eigen::MatrixXd& x = tape.out_x[step];
  const Eigen::MatrixXd& t = tape.out_tanh[step];
  g->C.noalias() += dy * x.transpose();
  g->d += dy.rowwise().sum();
  g->Hv.noalias() += dy * t.transpose();
  const Eigen::MatrixXd dpre = TanhBackward(t, p_.Hv.transpose() * dy);
  g->Hx.noalias() += dpre * x.transpose();
  g->hb += dpre.rowwise().sum();
  return p_.C.transpose() * dy + p_.Hx.transpose() * dpre;
}

void SsNet::EncodeBackward(const SsTape& tape, const Eigen::MatrixXd& dx0, SsParameters* g) const {
  g->e0 += dx0.rowwise().sum();
  g->E.noalias() += dx0 * tape.z.transpose();
  g->Ev.noalias() += dx0 * tape.enc_tanh.transpose();
  const Eigen::MatrixXd dpre = TanhBackward(tape.enc_tanh, p_.Ev.transpose() * dx0);
  g->Ew.noalias() += dpre * tape.z.transpose();
  g->eb += dpre.rowwise().sum();
}

}  // namespace ugv
