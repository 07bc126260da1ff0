#pragma once
// Hybrid grey-box structures: a registered structure (the base) plus a small
// neural network added to its state derivative, fitted jointly with the
// physical parameters (docs/identification.md, "Hybrid: grey box + neural
// residual"):
//
//   dx/dt = f(x, u, theta) + R W2 tanh(W1 z + b1),   z = [(x - c_x) / s_x ; (u - c_u) / s_u]
//   y     = g(x, u, theta)
//
// H hidden tanh units; R = diag(r), r_i a typical rate of state i; c, s the
// centre and spread of the states and inputs. With z of unit magnitude and
// rates in units of r, W1, b1 and W2 are dimensionless, so one penalty (and
// one prior) fits every structure, unit and sample time. The scalings are
// fixed parameters (set from the grey box's free run on the estimation data,
// SetHybridScales), the weights free ones: the network is an ordinary part of
// the parameter list, so the fit, the intervals, the model file and the plant
// need nothing else. Parameters: the base's, then
//
//   residual_x_centre_i, residual_x_scale_i, residual_u_centre_j,
//   residual_u_scale_j, residual_rate_scale_i      (fixed)
//   residual_w1_h_k   (k < n_x: state k, else input k - n_x)
//   residual_b1_h, residual_w2_i_h                 (free)
//
// The structure is named "BASE+residualH" ("cascaded-tanks+residual8"): the
// registry (greybox_registry.h) makes it from that name, so a model file
// reloads it as any structure.

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/greybox/greybox.h"

namespace ugv {

/// Most hidden units of a residual network.
inline constexpr int kHybridMaxUnits = 64;

/// The hybrid of `base` with `units` (1 .. kHybridMaxUnits) hidden units.
/// Throws InputError naming `where` for a unit count out of range, a base
/// that is itself a hybrid, or one with parameters named residual_*.
std::shared_ptr<const GreyboxStructure> HybridStructure(
    std::shared_ptr<const GreyboxStructure> base, int units, const std::string& where);

/// "BASE+residualH" split into (BASE, H); false for a name of another form.
bool ParseHybridName(std::string_view name, std::string* base, int* units);
/// "cascaded-tanks+residual8".
std::string HybridName(const std::string& base, int units);

/// The base structure and hidden units of a hybrid; nullptr and 0 for a
/// structure that is not one.
std::shared_ptr<const GreyboxStructure> HybridBase(const GreyboxStructure& s);
int HybridUnits(const GreyboxStructure& s);

/// Whether parameter `name` is one of the network's weights (W1, b1, W2).
bool IsResidualWeight(const std::string& name);

/// Sets the fixed scalings of a hybrid model from the free run of its base
/// part (the network off) on `data`, from each experiment's fit start state:
/// c_x, s_x the mean and standard deviation of every state over the runs,
/// c_u, s_u those of every input, r_i the root mean square of df_i/dt along
/// the runs (a spread that vanishes falls back to the base's state scale, to
/// 1 for an input, to s_x / Ts for a rate). Throws InputError for a model that
/// is not a hybrid or a free run that is not finite.
void SetHybridScales(GreyboxModel& model, const Dataset& data);

/// The start of the network: W2 = 0 (the model starts at its grey box), W1
/// drawn N(0, 1 / (n_x + n_u)) and b1 N(0, 1) from `seed` (units spread over the
/// unit-scaled inputs, none saturated at the centre).
void InitialiseHybridWeights(GreyboxModel& model, std::uint64_t seed);

/// The grey box inside a hybrid model: the base structure with the hybrid's
/// base parameters (values, bounds, fixed flags), initial states and estimate.
GreyboxModel HybridBaseModel(const GreyboxModel& hybrid);

/// Mean square of the weighted free-run residuals of `model` (greybox_fit.h's
/// weighting, the runs from the fit start states) on `data`, with the
/// network's output weights W2 set to zero: the grey box's residual variance.
double GreyboxResidualVariance(const GreyboxModel& model, const Dataset& data);

/// Per parameter of `model`: `weight` for every network weight, 0 for the
/// others (GreyboxFitOptions::penalty).
std::vector<double> HybridPenalty(const GreyboxModel& model, double weight);

}  // namespace ugv
