#pragma once
// The regressor-to-output map of one NARX output, behind one interface (as
// MATLAB's idWaveletNetwork / idSigmoidNetwork / idLinear).
//
// Every map works on the centred, projected regressor  xq = (x - r) Q , where
// r is the mean of the estimation regressors and Q comes from their PCA
// (columns: principal directions divided by the component's standard
// deviation, so that xq is white on the estimation data). Following MATLAB,
// the linear part is  d + xq L  (MATLAB's (x-r) P L with P = Q here). r and Q
// are fixed at initialisation; the parameter vector theta holds only the
// coefficients the Levenberg–Marquardt search refines.

#include <Eigen/Core>
#include <iosfwd>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "ugv/core/json.h"

namespace ugv {

class NonlinearityKind;  // nonlinearity_kind.h

/// A nonlinearity family by its registered name (the model-file tag, e.g.
/// "wavenet"). The families live in the registry (nonlinearity_kind.h): a
/// value of this type only ever names a registered one.
class NonlinearityType {
 public:
  /// The built-in families (nonlinearity_kind.cpp registers them).
  static const NonlinearityType kWavenet, kSigmoidnet, kLinear, kPolynomial;
  /// The registered family called `name`; throws InputError naming `where`
  /// and the registered names for any other.
  static NonlinearityType Named(std::string_view name, const std::string& where = "nonlinearity");
  constexpr std::string_view name() const { return name_; }
  friend constexpr bool operator==(NonlinearityType a, NonlinearityType b) {
    return a.name_ == b.name_;
  }

 private:
  friend class NonlinearityRegistry;
  constexpr explicit NonlinearityType(std::string_view name) : name_(name) {}
  std::string_view name_;  ///< a literal or a registry entry's name (both live for the program)
};
inline constexpr NonlinearityType NonlinearityType::kWavenet{"wavenet"};
inline constexpr NonlinearityType NonlinearityType::kSigmoidnet{"sigmoidnet"};
inline constexpr NonlinearityType NonlinearityType::kLinear{"linear"};
inline constexpr NonlinearityType NonlinearityType::kPolynomial{"polynomial"};
std::ostream& operator<<(std::ostream& os, NonlinearityType t);

/// Every registered family, in the order help texts list them.
std::vector<NonlinearityType> AllNonlinearityTypes();
/// NonlinearityType::Named: throws InputError naming `where` and the registered names.
NonlinearityType ParseNonlinearityType(const std::string& text,
                                       const std::string& where = "nonlinearity");
std::string ToString(NonlinearityType t);
/// "wavenet, sigmoidnet, linear, polynomial": the registered names (for help texts).
std::string NonlinearityTypeList();

/// Centring and projection of the regressors: xq = (x - mean) * Q.
struct RegressorProjection {
  Eigen::VectorXd mean;  ///< r, size n (regressor dimension)
  Eigen::MatrixXd Q;     ///< n x q, q <= n

  int input_dim() const { return static_cast<int>(mean.size()); }
  int dim() const { return static_cast<int>(Q.cols()); }
  /// Identity projection without centring (ARX: coefficients act on raw regressors).
  static RegressorProjection Identity(int n);
  /// PCA of the rows of X: directions with a standard deviation below
  /// 1e-9 of the largest are dropped (collinear regressors).
  static RegressorProjection Pca(const Eigen::MatrixXd& X);
  /// Projects every row of X.
  Eigen::MatrixXd Apply(const Eigen::MatrixXd& X) const;
};

/// A change of units of a map's regressors and output. A map fitted on the
/// scaled data  x_s = (x - x_offset) / x_scale  (per regressor) and
/// y_s = (y - y_offset) / y_scale  becomes, after Rescale, the same map on the
/// raw data:  F(x) = y_offset + y_scale F_s((x - x_offset) / x_scale).
struct RegressorScaling {
  Eigen::VectorXd x_offset;
  Eigen::VectorXd x_scale;  ///< > 0
  double y_offset = 0.0;
  double y_scale = 1.0;  ///< > 0
};

class Nonlinearity {
 public:
  virtual ~Nonlinearity() = default;
  /// The family's registered name, also the model-file tag ("wavenet", ...).
  virtual std::string type() const = 0;
  virtual std::string Describe() const = 0;
  virtual std::unique_ptr<Nonlinearity> Clone() const = 0;
  /// The map's size: units of a network, terms of a polynomial, 0 for a
  /// linear map (what the divergence guard halves, fit.h).
  virtual int Size() const { return 0; }

  const RegressorProjection& projection() const { return projection_; }
  int input_dim() const { return projection_.input_dim(); }
  int num_parameters() const { return static_cast<int>(theta_.size()); }
  const Eigen::VectorXd& parameters() const { return theta_; }
  void set_parameters(const Eigen::VectorXd& theta);

  /// F(x; theta) for a regressor x (size input_dim()).
  double Evaluate(const double* x) const { return Evaluate(theta_.data(), x, nullptr, nullptr); }
  /// F(x; theta) at an explicit theta; fills dF/dtheta (num_parameters()) and
  /// dF/dx (input_dim()) when the pointers are not null. Allocation-free.
  virtual double Evaluate(const double* theta, const double* x, double* dtheta,
                          double* dx) const = 0;
  /// F at `rows` regressors (row t at x + t * stride) at theta into f[t];
  /// with `dtheta`, dF/dtheta of row t into dtheta[t * num_parameters() ..].
  /// For the refinement's batches of rows (refine.h). The default calls
  /// Evaluate row by row; a map that computes a batch otherwise (vectorised
  /// over its units) agrees with Evaluate to rounding.
  virtual void EvaluateRows(const double* theta, const double* x, Eigen::Index stride, int rows,
                            double* f, double* dtheta) const;

  /// Turns a map fitted on scaled data into the map on raw data (exact).
  virtual void Rescale(const RegressorScaling& s) = 0;

  /// The map as a JSON object (format in docs/identification.md).
  virtual nlohmann::json ToJson() const = 0;

 protected:
  Nonlinearity(RegressorProjection p, Eigen::VectorXd theta)
      : projection_(std::move(p)), theta_(std::move(theta)) {}
  /// Called after set_parameters, for maps that keep data derived from theta.
  virtual void ParametersChanged() {}
  /// xq = (x - r) Q into `xq` (size projection().dim()).
  void Project(const double* x, double* xq) const;
  /// dF/dx = Q dF/dxq.
  void BackProject(const double* dxq, double* dx) const;
  nlohmann::json ProjectionJson() const;
  /// Folds the regressor part of `s` into the projection:
  /// ((x - o)/s - r) Q = (x - (o + s r)) diag(1/s) Q.
  void FoldIntoProjection(const RegressorScaling& s);
  /// Output scaling of maps whose output is linear in theta = [d, L (q), units
  /// of `stride` parameters with the unit's coefficient first]: d <- o + s d,
  /// L <- s L, a <- s a.
  void ScaleLinearOutput(const RegressorScaling& s, int units, int stride);

  RegressorProjection projection_;
  Eigen::VectorXd theta_;
};

/// y = d + xq L (the offset d is omitted for ARX). theta = [d,] L.
class LinearMap final : public Nonlinearity {
 public:
  LinearMap(RegressorProjection p, bool has_offset, Eigen::VectorXd theta);
  std::string type() const override { return "linear"; }
  std::string Describe() const override { return "linear"; }
  std::unique_ptr<Nonlinearity> Clone() const override {
    return std::make_unique<LinearMap>(*this);
  }
  double Evaluate(const double* theta, const double* x, double* dtheta, double* dx) const override;
  using Nonlinearity::Evaluate;
  nlohmann::json ToJson() const override;
  static std::unique_ptr<LinearMap> FromJson(const nlohmann::json& j, const std::string& where);
  bool has_offset() const { return has_offset_; }
  /// Needs s.y_offset = 0 when the map has no offset.
  void Rescale(const RegressorScaling& s) override;

 private:
  bool has_offset_;
};

/// The family of LinearMap with an offset on PCA-projected regressors
/// ("linear"; the registry entry, nonlinearity_kind.h).
const NonlinearityKind& LinearMapKind();

/// Reads a map written by ToJson, by the registered family its "type" names;
/// `where` names the file and field for errors.
std::unique_ptr<Nonlinearity> NonlinearityFromJson(const nlohmann::json& j,
                                                   const std::string& where);

/// Reads the "mean" and "projection" fields of a map.
RegressorProjection ProjectionFromJson(const nlohmann::json& j, const std::string& where);

}  // namespace ugv
