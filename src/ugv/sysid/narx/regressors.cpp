#include "ugv/sysid/narx/regressors.h"

#include <fmt/format.h>

#include <algorithm>

#include "ugv/core/error.h"

namespace ugv {

NarxOrders NarxOrders::Uniform(int ny, int nu, int na, int nb, int nk) {
  NarxOrders o;
  o.na = Eigen::MatrixXi::Constant(ny, ny, na);
  o.nb = Eigen::MatrixXi::Constant(ny, nu, nb);
  o.nk = Eigen::MatrixXi::Constant(ny, nu, nk);
  return o;
}

NarxOrders NarxOrders::ThesisPreset() {
  NarxOrders o;
  o.na.resize(2, 2);
  o.na << 1, 0, 0, 1;
  o.nb.resize(2, 2);
  o.nb << 2, 2, 2, 2;
  o.nk.resize(2, 2);
  o.nk << 1, 0, 0, 1;
  return o;
}

void ValidateOrders(const NarxOrders& o, int ny, int nu) {
  auto check = [](const Eigen::MatrixXi& m, const char* name, int rows, int cols) {
    if (m.rows() != rows || m.cols() != cols)
      throw InputError(
          fmt::format("order '{}' must be {}x{} for {} outputs and {} inputs, got {}x{}", name,
                      rows, cols, rows, cols == rows ? cols : cols, m.rows(), m.cols()));
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      for (Eigen::Index c = 0; c < m.cols(); ++c)
        if (m(r, c) < 0 || m(r, c) > 1000)
          throw InputError(fmt::format("order '{}'({},{}) = {} must be in 0 .. 1000", name, r + 1,
                                       c + 1, m(r, c)));
  };
  check(o.na, "na", ny, ny);
  check(o.nb, "nb", ny, nu);
  check(o.nk, "nk", ny, nu);
  for (int i = 0; i < ny; ++i)
    if (o.na.row(i).sum() + o.nb.row(i).sum() == 0)
      throw InputError(fmt::format(
          "orders give output {} no regressor (all na and nb of its row are 0)", i + 1));
}

Eigen::MatrixXi ParseOrderMatrix(const std::vector<int>& values, int rows, int cols,
                                 const std::string& flag) {
  if (values.size() != 1 && values.size() != static_cast<std::size_t>(rows * cols))
    throw InputError(fmt::format("{}: expected 1 or {} values ({}x{}, row-major), got {}", flag,
                                 rows * cols, rows, cols, values.size()));
  for (const int v : values)
    if (v < 0 || v > 1000)
      throw InputError(fmt::format("{}: order {} must be in 0 .. 1000", flag, v));
  if (values.size() == 1) return Eigen::MatrixXi::Constant(rows, cols, values[0]);
  Eigen::MatrixXi m(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) m(r, c) = values[static_cast<std::size_t>(r * cols + c)];
  return m;
}

RegressorLayout::RegressorLayout(const NarxOrders& o) {
  UGV_DEMAND(o.na.rows() == o.na.cols() && o.nb.rows() == o.na.rows() &&
             o.nk.rows() == o.na.rows() && o.nk.cols() == o.nb.cols());
  terms_.resize(static_cast<std::size_t>(o.ny()));
  for (int i = 0; i < o.ny(); ++i) {
    auto& t = terms_[static_cast<std::size_t>(i)];
    for (int j = 0; j < o.ny(); ++j)
      for (int l = 1; l <= o.na(i, j); ++l) {
        t.push_back({true, j, l});
        max_lag_ = std::max(max_lag_, l);
      }
    for (int k = 0; k < o.nu(); ++k)
      for (int l = 0; l < o.nb(i, k); ++l) {
        t.push_back({false, k, o.nk(i, k) + l});
        max_lag_ = std::max(max_lag_, o.nk(i, k) + l);
      }
  }
}

std::vector<std::string> RegressorLayout::Names(int output, const std::vector<Channel>& inputs,
                                                const std::vector<Channel>& outputs) const {
  std::vector<std::string> names;
  for (const auto& t : terms(output)) {
    const auto& ch = t.is_output ? outputs : inputs;
    const std::string base = static_cast<std::size_t>(t.channel) < ch.size()
                                 ? ch[static_cast<std::size_t>(t.channel)].name
                                 : fmt::format("{}{}", t.is_output ? 'y' : 'u', t.channel + 1);
    names.push_back(t.lag == 0 ? fmt::format("{}(t)", base) : fmt::format("{}(t-{})", base, t.lag));
  }
  return names;
}

RegressionData BuildRegressors(const Eigen::MatrixXd& u, const Eigen::MatrixXd& y,
                               const RegressorLayout& layout, int output) {
  const Eigen::Index n = y.rows(), lag = layout.max_lag();
  const Eigen::Index rows = std::max<Eigen::Index>(0, n - lag);
  const auto& terms = layout.terms(output);
  RegressionData d{Eigen::MatrixXd(rows, static_cast<Eigen::Index>(terms.size())),
                   Eigen::VectorXd(rows)};
  for (std::size_t c = 0; c < terms.size(); ++c) {
    const auto& t = terms[c];
    const Eigen::MatrixXd& src = t.is_output ? y : u;
    d.X.col(static_cast<Eigen::Index>(c)) = src.col(t.channel).segment(lag - t.lag, rows);
  }
  if (rows > 0) d.y = y.col(output).tail(rows);
  return d;
}

RegressionData BuildRegressors(const Dataset& data, const RegressorLayout& layout, int output) {
  std::vector<RegressionData> parts;
  Eigen::Index rows = 0;
  for (const auto& e : data.experiments()) {
    parts.push_back(BuildRegressors(e.u, e.y, layout, output));
    rows += parts.back().y.rows();
  }
  RegressionData d{Eigen::MatrixXd(rows, layout.dim(output)), Eigen::VectorXd(rows)};
  Eigen::Index at = 0;
  for (const auto& p : parts) {
    d.X.middleRows(at, p.y.rows()) = p.X;
    d.y.segment(at, p.y.rows()) = p.y;
    at += p.y.rows();
  }
  return d;
}

}  // namespace ugv
