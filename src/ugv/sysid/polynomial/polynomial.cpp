#include "ugv/sysid/polynomial/polynomial.h"

#include <fmt/format.h>

#include <algorithm>
#include <functional>
#include <map>

#include "ugv/core/error.h"
#include "ugv/sysid/narx/nonlinearity_kind.h"
#include "ugv/sysid/polynomial/frols.h"

namespace ugv {

PolynomialMap::PolynomialMap(int regressors, std::vector<Monomial> terms, Eigen::VectorXd theta)
    : Nonlinearity(RegressorProjection::Identity(regressors), std::move(theta)),
      terms_(std::move(terms)) {
  UGV_DEMAND(theta_.size() == static_cast<Eigen::Index>(terms_.size()));
  for (const auto& m : terms_) {
    UGV_DEMAND(std::is_sorted(m.begin(), m.end()));
    for (int j : m) UGV_DEMAND(j >= 0 && j < regressors);
  }
}

int PolynomialMap::degree() const {
  std::size_t d = 0;
  for (const auto& m : terms_) d = std::max(d, m.size());
  return static_cast<int>(d);
}

std::string PolynomialMap::Describe() const {
  return fmt::format("polynomial degree {}, {} terms", degree(), terms_.size());
}

double PolynomialMap::Evaluate(const double* theta, const double* x, double* dtheta,
                               double* dx) const {
  const int n = input_dim();
  if (dx) std::fill(dx, dx + n, 0.0);
  double y = 0.0;
  for (std::size_t m = 0; m < terms_.size(); ++m) {
    const Monomial& t = terms_[m];
    double p = 1.0;
    for (int j : t) p *= x[j];
    y += theta[m] * p;
    if (dtheta) dtheta[m] = p;
    if (dx) {
      // d/dx_j of the product: drop one factor at a time (exact also at x_j = 0).
      for (std::size_t f = 0; f < t.size(); ++f) {
        if (f > 0 && t[f] == t[f - 1]) continue;  // a repeated factor is counted below
        int power = 0;
        double rest = 1.0;
        for (std::size_t g = 0; g < t.size(); ++g) {
          if (t[g] == t[f])
            ++power;
          else
            rest *= x[t[g]];
        }
        double xp = 1.0;
        for (int k = 1; k < power; ++k) xp *= x[t[f]];
        dx[t[f]] += theta[m] * power * xp * rest;
      }
    }
  }
  return y;
}

void PolynomialMap::Rescale(const RegressorScaling& s) {
  // Monomials of scaled regressors x_j / s_j are the raw monomials divided by
  // the product of the scales; offsets would mix terms, so there are none.
  UGV_DEMAND(s.x_offset.size() == input_dim() && s.x_scale.size() == input_dim());
  UGV_DEMAND((s.x_offset.array() == 0.0).all());
  int constant = -1;
  for (std::size_t m = 0; m < terms_.size(); ++m) {
    double div = 1.0;
    for (int j : terms_[m]) div *= s.x_scale[j];
    theta_[static_cast<Eigen::Index>(m)] *= s.y_scale / div;
    if (terms_[m].empty()) constant = static_cast<int>(m);
  }
  if (s.y_offset != 0.0) {
    UGV_DEMAND(constant >= 0);
    theta_[constant] += s.y_offset;
  }
}

std::string PolynomialMap::TermName(const Monomial& m, const std::vector<std::string>& names) {
  if (m.empty()) return "1";
  std::string s;
  for (std::size_t f = 0; f < m.size();) {
    std::size_t g = f;
    while (g < m.size() && m[g] == m[f]) ++g;
    const auto j = static_cast<std::size_t>(m[f]);
    const std::string name = j < names.size() ? names[j] : fmt::format("x{}", j + 1);
    s += (s.empty() ? "" : "*") + name;
    if (g - f > 1) s += fmt::format("^{}", g - f);
    f = g;
  }
  return s;
}

nlohmann::json PolynomialMap::ToJson() const {
  nlohmann::json terms = nlohmann::json::array();
  for (const auto& m : terms_) terms.push_back(m);
  return {{"type", "polynomial"},
          {"regressors", input_dim()},
          {"terms", terms},
          {"coefficients", ugv::ToJson(theta_)}};
}

std::unique_ptr<PolynomialMap> PolynomialMap::FromJson(const nlohmann::json& j,
                                                       const std::string& where) {
  const auto& n_field = JsonField(j, "regressors", where);
  if (!n_field.is_number_integer() || n_field.get<int>() < 1 || n_field.get<int>() > 10000)
    throw InputError(fmt::format("{}.regressors: must be an integer in 1 .. 10000", where));
  const int n = n_field.get<int>();
  const auto& t = JsonField(j, "terms", where);
  if (!t.is_array()) throw InputError(fmt::format("{}.terms: must be an array", where));
  std::vector<Monomial> terms;
  for (std::size_t m = 0; m < t.size(); ++m) {
    const std::string w = fmt::format("{}.terms[{}]", where, m);
    if (!t[m].is_array() || t[m].size() > 16)
      throw InputError(fmt::format("{}: must be an array of at most 16 regressor indices", w));
    Monomial mono;
    for (const auto& v : t[m]) {
      if (!v.is_number_integer() || v.get<int>() < 0 || v.get<int>() >= n)
        throw InputError(
            fmt::format("{}: regressor indices must be integers in 0 .. {}", w, n - 1));
      mono.push_back(v.get<int>());
    }
    if (!std::is_sorted(mono.begin(), mono.end()))
      throw InputError(fmt::format("{}: regressor indices must be in ascending order", w));
    terms.push_back(std::move(mono));
  }
  Eigen::VectorXd theta = JsonVector(JsonField(j, "coefficients", where), where + ".coefficients",
                                     static_cast<Eigen::Index>(terms.size()));
  if (!theta.allFinite())
    throw InputError(fmt::format("{}.coefficients: must be finite numbers", where));
  return std::make_unique<PolynomialMap>(n, std::move(terms), std::move(theta));
}

std::vector<Monomial> AllMonomials(int regressors, int degree) {
  std::vector<Monomial> out{{}};
  Monomial m;
  std::function<void(int, int)> grow = [&](int first, int left) {
    if (left == 0) {
      out.push_back(m);
      return;
    }
    for (int j = first; j < regressors; ++j) {
      m.push_back(j);
      grow(j, left - 1);
      m.pop_back();
    }
  };
  for (int d = 1; d <= degree; ++d) grow(0, d);
  return out;
}

namespace {

/// Polynomial maps: terms chosen by FROLS (or given, e.g. by the structure
/// search of polynomial_search.h), coefficients by least squares.
class PolynomialKind final : public NonlinearityKind {
 public:
  std::string name() const override { return "polynomial"; }
  std::string summary() const override {
    return "polynomial of the raw regressors, terms chosen by FROLS";
  }
  std::unique_ptr<Nonlinearity> FromJson(const nlohmann::json& j,
                                         const std::string& where) const override {
    return PolynomialMap::FromJson(j, where);
  }

  OutputFit Fit(const OutputFitProblem& p) const override {
    const NarxFitOptions& options = p.options;
    const int i = p.output;
    const int n = p.layout.dim(i);
    OutputFit out;
    if (static_cast<std::size_t>(i) < options.polynomial_terms.size()) {
      const std::vector<Monomial>& terms = options.polynomial_terms[static_cast<std::size_t>(i)];
      for (const Monomial& m : terms)
        for (int j : m)
          if (j < 0 || j >= n)
            throw InputError(fmt::format("{}: a given term uses regressor {} of {}", p.what, j, n));
      out.map = std::make_unique<PolynomialMap>(
          n, terms,
          PrefixCoefficients(p.data.X, p.data.y, terms, options.polynomial.forgetting).back());
      out.initial = out.map->Clone();
      return out;
    }
    FrolsOptions fo = options.polynomial;
    fo.interrupt = options.interrupt;
    if (options.progress)
      fo.progress = [&options, i](int terms, double rss) {
        options.progress({"frols", i, terms, 0.5 * rss});
      };
    FrolsResult r = Frols(p.data.X, p.data.y, fo, p.what);
    out.map = std::make_unique<PolynomialMap>(n, std::move(r.terms), std::move(r.coefficients));
    out.initial = out.map->Clone();
    return out;
  }

  /// FROLS chooses the terms: at least a constant and one more.
  Eigen::Index ParameterCount(int, int) const override { return 2; }
  /// Offsets would mix the terms: the data is scaled without centring.
  bool centres_data() const override { return false; }

  int smallest_size() const override { return 1; }
  std::string size_name() const override { return "terms"; }
  int HalveSize(NarxFitOptions& o, int largest) const override {
    o.polynomial.max_terms = std::max(1, largest / 2);
    for (auto& terms : o.polynomial_terms)  // given terms: keep the first half
      terms.resize(std::min(terms.size(), static_cast<std::size_t>(std::max(1, largest / 2))));
    return o.polynomial.max_terms;
  }
};

}  // namespace

const NonlinearityKind& PolynomialMapKind() {
  static const PolynomialKind kind;
  return kind;
}

}  // namespace ugv
