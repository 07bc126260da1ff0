#pragma once
// The network of a neural state-space model (docs/identification.md, "Neural
// state space"), in normalised units (inputs and outputs scaled to zero mean
// and unit spread by the model, ss_model.h):
//
//   f(x, u) = A x + B u + c + V tanh(Wx x + Wu u + b)          (state derivative)
//   x(k+1)  = x(k) + a f(x(k), u(k))        Euler (discrete time), or
//             one classical Runge-Kutta step of length a (continuous time)
//   y(k)    = C x(k) + d + Hv tanh(Hx x(k) + hb)                (output map)
//   x(n)    = e0 + E z + Ev tanh(Ew z + eb)                     (encoder)
//
// z holds the past `window` samples of outputs and inputs, oldest first
// ([y(k-n); u(k-n); ...; y(k-1); u(k-1)]). a = Ts / tau is the time-scale
// normalisation (as in CT-SUBNET): the network sees time in units of tau.
//
// Known structure (priors) is a mask over the parameters: a masked entry keeps
// its value. An output that is a position p of a velocity v (SsPriors) has
// dp/dt = g v exactly (row p of A is g e_v, with g the gain that gives v unit
// spread), y = x_p with no offset, no dependence of f or of the other outputs
// on x_p (the dynamics of a motor and load do not depend on where it stands),
// and the encoder starts x_p from the last measured position: x_p(n) =
// y_p(n-1) + its encoder row, whose inputs are the past positions relative to
// y_p(n-1).
//
// Every operation is batched: a state is nx x B (B sequences side by side), so
// the free run of one experiment, a plant step and a training mini-batch share
// one code path. Backward passes accumulate exact gradients (reverse mode).

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

namespace ugv {

enum class SsTime { kDiscrete, kContinuous };

/// The parameters (and, with the same shapes, their gradients, masks and
/// optimiser moments).
struct SsParameters {
  Eigen::MatrixXd A, B, V, Wx, Wu, C, Hv, Hx, E, Ev, Ew;
  Eigen::VectorXd c, b, d, hb, e0, eb;

  /// Every block, in a fixed order (the file's and Flatten's), with its name.
  using Matrix = Eigen::MatrixXd SsParameters::*;
  using Vector = Eigen::VectorXd SsParameters::*;
  static const std::vector<std::pair<const char*, Matrix>>& Matrices();
  static const std::vector<std::pair<const char*, Vector>>& Vectors();

  /// Zeros of the same shapes.
  SsParameters ZerosLike() const;
  int size() const;
  /// All blocks as one vector (matrices then vectors, column-major), and back.
  Eigen::VectorXd Flatten() const;
  void Unflatten(const Eigen::VectorXd& v);
};

/// What a user knows about the system.
struct SsPriors {
  /// Per output: whether it is a position (its derivative is a state).
  std::vector<bool> position;
  /// Per position output: dx_p/dt = gain x_v (normalised units); the fit sets
  /// it so that the velocity state has unit spread (missing: 1).
  std::vector<double> velocity_gain;
};

/// Sizes and settings of a network.
struct SsShape {
  int nx = 2, nu = 1, ny = 1;
  int hidden = 16;          ///< tanh units of f
  int output_hidden = 0;    ///< tanh units of the output map (0: linear)
  int encoder_hidden = 16;  ///< tanh units of the encoder
  int window = 5;           ///< encoder window, samples
  SsTime time = SsTime::kContinuous;
  double step = 1.0;  ///< a = Ts / tau
  SsPriors priors;
  /// Per output: its position state (-1: none); filled by SsNet.
  std::vector<int> position_state;
  /// Per output: the velocity state of its position (-1: none).
  std::vector<int> velocity_state;
  int encoder_inputs() const { return window * (ny + nu); }
};

/// What a forward pass keeps for its backward pass (Advance appends one entry
/// per stage, Output one per call).
struct SsTape {
  std::vector<Eigen::MatrixXd> stage_x;     ///< per step and stage: the stage's state
  std::vector<Eigen::MatrixXd> stage_tanh;  ///< per step and stage: tanh of f's hidden layer
  std::vector<Eigen::MatrixXd> out_x;       ///< per output call: the state
  std::vector<Eigen::MatrixXd> out_tanh;    ///< per output call: tanh of its hidden layer
  Eigen::MatrixXd z, enc_tanh;              ///< the encoder's input and hidden layer
  void Clear() { stage_x.clear(), stage_tanh.clear(), out_x.clear(), out_tanh.clear(); }
};

class SsNet {
 public:
  SsNet() = default;
  /// A network with the given shape, priors applied; weights drawn with `seed`.
  SsNet(SsShape shape, unsigned long long seed);
  /// A network from saved parameters (mask rebuilt from the shape).
  SsNet(SsShape shape, SsParameters p);

  const SsShape& shape() const { return shape_; }
  const SsParameters& params() const { return p_; }
  SsParameters& mutable_params() { return p_; }
  /// 1 where a parameter is free, 0 where the structure fixes it.
  const SsParameters& mask() const { return mask_; }
  int num_free() const;

  /// The encoder input of the window [k - window, k) of normalised records
  /// (yn: N x ny, un: N x nu), positions relative to the last one.
  /// `anchor` (nx) receives the last measured position of each position state.
  void EncoderInputAt(const Eigen::MatrixXd& yn, const Eigen::MatrixXd& un, Eigen::Index k,
                      Eigen::Ref<Eigen::VectorXd> z, Eigen::Ref<Eigen::VectorXd> anchor) const;
  /// x(n) from the encoder inputs z (encoder_inputs x B) and anchors (nx x B).
  Eigen::MatrixXd Encode(const Eigen::MatrixXd& z, const Eigen::MatrixXd& anchor,
                         SsTape* tape = nullptr) const;
  /// One sample: x <- x + a f (Euler or RK4) under u (nu x B).
  Eigen::MatrixXd Advance(const Eigen::MatrixXd& x, const Eigen::MatrixXd& u,
                          SsTape* tape = nullptr) const;
  Eigen::MatrixXd Output(const Eigen::MatrixXd& x, SsTape* tape = nullptr) const;

  /// Backward passes: given the loss gradient w.r.t. the result, add the
  /// parameter gradients to *g and return the gradient w.r.t. the state.
  /// `step` indexes the tape's Advance / Output calls.
  Eigen::MatrixXd OutputBackward(const SsTape& tape, std::size_t step, const Eigen::MatrixXd& dy,
                                 SsParameters* g) const;
  Eigen::MatrixXd AdvanceBackward(const SsTape& tape, std::size_t step, const Eigen::MatrixXd& u,
                                  const Eigen::MatrixXd& dx_next, SsParameters* g) const;
  void EncodeBackward(const SsTape& tape, const Eigen::MatrixXd& dx0, SsParameters* g) const;

 private:
  Eigen::MatrixXd F(const Eigen::MatrixXd& x, const Eigen::MatrixXd& u, Eigen::MatrixXd* t) const;
  Eigen::MatrixXd FBackward(const Eigen::MatrixXd& x, const Eigen::MatrixXd& t,
                            const Eigen::MatrixXd& u, const Eigen::MatrixXd& df,
                            SsParameters* g) const;
  void BuildMask();
  void ApplyPriors();

  SsShape shape_;
  SsParameters p_, mask_;
};

}  // namespace ugv
