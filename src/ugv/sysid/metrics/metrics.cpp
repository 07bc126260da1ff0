#include "ugv/sysid/metrics/metrics.h"

#include <fmt/format.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

#include "ugv/core/error.h"

namespace ugv {

double Median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double Nrmse(const Eigen::VectorXd& y, const Eigen::VectorXd& yhat) {
  UGV_DEMAND(y.size() == yhat.size() && y.size() > 0);
  const double den = (y.array() - y.mean()).matrix().norm();
  const double num = (y - yhat).norm();
  if (den == 0.0) return num == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
  return num / den;
}

double FitPercent(const Eigen::VectorXd& y, const Eigen::VectorXd& yhat) {
  return 100.0 * (1.0 - Nrmse(y, yhat));
}

double Rmse(const Eigen::VectorXd& y, const Eigen::VectorXd& yhat) {
  UGV_DEMAND(y.size() == yhat.size() && y.size() > 0);
  return std::sqrt((y - yhat).squaredNorm() / static_cast<double>(y.size()));
}

double Fpe(const Eigen::MatrixXd& errors, int d) {
  const double n = static_cast<double>(errors.rows());
  if (static_cast<double>(d) >= n) return std::numeric_limits<double>::infinity();
  const Eigen::MatrixXd cov = errors.transpose() * errors / n;
  return cov.determinant() * (1.0 + d / n) / (1.0 - d / n);
}

DatasetMetrics ScoreRuns(const Dataset& data, const std::vector<Eigen::MatrixXd>& predicted,
                         const std::vector<Eigen::MatrixXd>& simulated,
                         const std::vector<Eigen::MatrixXd>* held, Eigen::Index skip,
                         const OutputEnvelope& env, int num_parameters) {
  const int ny = data.ny();
  const auto& ex = data.experiments();
  UGV_DEMAND(predicted.size() == ex.size() && simulated.size() == ex.size() &&
             (!held || held->size() == ex.size()));
  Eigen::Index rows = 0;
  for (const auto& e : ex) rows += std::max<Eigen::Index>(0, e.samples() - skip);
  if (rows == 0)
    throw InputError(fmt::format(
        "too few samples: no experiment is longer than the model's {} initial samples", skip));
  Eigen::MatrixXd y(rows, ny), pred(rows, ny), sim(rows, ny);
  Eigen::MatrixXd hold(held ? rows : 0, ny);
  Eigen::Index at = 0;
  for (std::size_t k = 0; k < ex.size(); ++k) {
    const Eigen::Index n = ex[k].samples() - skip;
    if (n <= 0) continue;
    y.middleRows(at, n) = ex[k].y.bottomRows(n);
    pred.middleRows(at, n) = predicted[k].bottomRows(n);
    sim.middleRows(at, n) = simulated[k].bottomRows(n);
    if (held) hold.middleRows(at, n) = (*held)[k].bottomRows(n);
    at += n;
  }
  DatasetMetrics m;
  m.samples = rows;
  for (int i = 0; i < ny; ++i) {
    OutputMetrics o;
    o.name = data.outputs()[static_cast<std::size_t>(i)].name;
    o.fit_prediction_pct = FitPercent(y.col(i), pred.col(i));
    o.fit_simulation_pct = FitPercent(y.col(i), sim.col(i));
    o.rmse_prediction = Rmse(y.col(i), pred.col(i));
    o.rmse_simulation = Rmse(y.col(i), sim.col(i));
    o.nrmse_prediction = Nrmse(y.col(i), pred.col(i));
    o.nrmse_simulation = Nrmse(y.col(i), sim.col(i));
    for (Eigen::Index t = 0; t < rows && o.stable_free_run; ++t)
      o.stable_free_run = env.Contains(i, sim(t, i));
    if (held) {
      o.fit_simulation_held_pct = FitPercent(y.col(i), hold.col(i));
      o.rmse_simulation_held = Rmse(y.col(i), hold.col(i));
      o.nrmse_simulation_held = Nrmse(y.col(i), hold.col(i));
      for (Eigen::Index t = 0; t < rows && o.stable_free_run_held; ++t)
        o.stable_free_run_held = env.Contains(i, hold(t, i));
    }
    m.outputs.push_back(o);
  }
  m.fpe = Fpe(y - pred, num_parameters);
  m.held_scored = held != nullptr;
  return m;
}

DatasetMetrics EvaluateModel(const NarxModel& model, const Dataset& data, bool score_held_inputs) {
  if (data.ny() != model.ny() || data.nu() != model.nu())
    throw InputError(fmt::format("the model has {} inputs and {} outputs, the data {} and {}",
                                 model.nu(), model.ny(), data.nu(), data.ny()));
  const Eigen::Index lag = model.layout().max_lag();
  // Without direct input terms the held free run is the recorded one.
  const bool held_differs = score_held_inputs && model.has_direct_input_terms();
  std::vector<Eigen::MatrixXd> pred, sim, held;
  for (const auto& e : data.experiments()) {
    if (e.samples() <= lag) {
      pred.emplace_back();
      sim.emplace_back();
      if (score_held_inputs) held.emplace_back();
      continue;
    }
    pred.push_back(model.Predict(e.u, e.y));
    sim.push_back(model.Simulate(e.u, e.y.topRows(lag)));
    if (held_differs) held.push_back(model.SimulateHeld(e.u, e.y.topRows(lag)));
  }
  const OutputEnvelope env =
      model.envelope().empty() ? OutputEnvelope::Around(data) : model.envelope();
  return ScoreRuns(data, pred, sim,
                   !score_held_inputs ? nullptr
                   : held_differs     ? &held
                                      : &sim,
                   lag, env, model.num_parameters());
}

nlohmann::json MetricsToJson(const DatasetMetrics& m) {
  nlohmann::json outs = nlohmann::json::array();
  for (const auto& o : m.outputs) {
    nlohmann::json j = {{"name", o.name},
                        {"fit_prediction_pct", o.fit_prediction_pct},
                        {"fit_simulation_pct", o.fit_simulation_pct},
                        {"rmse_prediction", o.rmse_prediction},
                        {"rmse_simulation", o.rmse_simulation},
                        {"nrmse_prediction", o.nrmse_prediction},
                        {"nrmse_simulation", o.nrmse_simulation},
                        {"stable_free_run", o.stable_free_run}};
    if (m.held_scored) {
      j["fit_simulation_held_pct"] = o.fit_simulation_held_pct;
      j["rmse_simulation_held"] = o.rmse_simulation_held;
      j["nrmse_simulation_held"] = o.nrmse_simulation_held;
      j["stable_free_run_held"] = o.stable_free_run_held;
    }
    outs.push_back(std::move(j));
  }
  return {{"outputs", outs}, {"fpe", m.fpe}, {"samples", m.samples}};
}

std::string FormatMetrics(const std::string& title, const DatasetMetrics& m) {
  std::string s = fmt::format("{} ({} samples per output, FPE {:.4g})\n", title, m.samples, m.fpe);
  s += fmt::format("  {:<22} {:>10} {:>10} {:>11} {:>11} {:>10}", "output", "fit pred %",
                   "fit sim %", "RMSE pred", "RMSE sim", "NRMSE sim");
  s += m.held_scored ? fmt::format(" {:>10} {:>11}\n", "fit held %", "RMSE held") : "\n";
  for (const auto& o : m.outputs) {
    s += fmt::format("  {:<22} {:>10.2f} {:>10.2f} {:>11.4g} {:>11.4g} {:>10.4f}", o.name,
                     o.fit_prediction_pct, o.fit_simulation_pct, o.rmse_prediction,
                     o.rmse_simulation, o.nrmse_simulation);
    s += m.held_scored ? fmt::format(" {:>10.2f} {:>11.4g}\n", o.fit_simulation_held_pct,
                                     o.rmse_simulation_held)
                       : "\n";
  }
  if (m.held_scored)
    s += "  (held: the free run as the plant runs the model, each command held one sample: "
         "nk = 0 terms read u(t-1))\n";
  for (const auto& name : DivergedOutputs(m))
    s += fmt::format("  {}: the free run DIVERGED (left the output envelope)\n", name);
  for (const auto& name : DivergedHeldOutputs(m))
    s += fmt::format("  {}: the free run with held inputs DIVERGED (left the output envelope)\n",
                     name);
  return s;
}

std::vector<std::string> DivergedOutputs(const DatasetMetrics& m) {
  std::vector<std::string> out;
  for (const auto& o : m.outputs)
    if (!o.stable_free_run) out.push_back(o.name);
  return out;
}

std::vector<std::string> DivergedHeldOutputs(const DatasetMetrics& m) {
  std::vector<std::string> out;
  if (!m.held_scored) return out;
  for (const auto& o : m.outputs)
    if (!o.stable_free_run_held) out.push_back(o.name);
  return out;
}

std::vector<std::string> NonFiniteMetrics(const DatasetMetrics& m) {
  std::vector<std::string> out;
  for (const auto& o : m.outputs) {
    const std::pair<const char*, double> values[] = {
        {"fit_prediction_pct", o.fit_prediction_pct}, {"fit_simulation_pct", o.fit_simulation_pct},
        {"rmse_prediction", o.rmse_prediction},       {"rmse_simulation", o.rmse_simulation},
        {"nrmse_prediction", o.nrmse_prediction},     {"nrmse_simulation", o.nrmse_simulation}};
    for (const auto& [name, v] : values) {
      // A free run flagged as diverged is reported as such (DivergedOutputs).
      const bool simulation = std::string(name).find("simulation") != std::string::npos;
      if (!std::isfinite(v) && !(simulation && !o.stable_free_run))
        out.push_back(fmt::format("output '{}': {} = {}", o.name, name, v));
    }
    if (m.held_scored && o.stable_free_run_held) {
      const std::pair<const char*, double> held[] = {
          {"fit_simulation_held_pct", o.fit_simulation_held_pct},
          {"rmse_simulation_held", o.rmse_simulation_held},
          {"nrmse_simulation_held", o.nrmse_simulation_held}};
      for (const auto& [name, v] : held)
        if (!std::isfinite(v)) out.push_back(fmt::format("output '{}': {} = {}", o.name, name, v));
    }
  }
  if (std::isnan(m.fpe)) out.push_back("fpe = nan");
  return out;
}

std::vector<double> FreeRunErrorRatios(const DatasetMetrics& estimation,
                                       const DatasetMetrics& held_out) {
  std::vector<double> out;
  for (std::size_t i = 0; i < held_out.outputs.size(); ++i) {
    const OutputMetrics& v = held_out.outputs[i];
    if (i >= estimation.outputs.size() || estimation.outputs[i].name != v.name) {
      out.push_back(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    const OutputMetrics& e = estimation.outputs[i];
    const bool usable = e.stable_free_run && v.stable_free_run &&
                        std::isfinite(e.rmse_simulation) && std::isfinite(v.rmse_simulation);
    if (!usable)
      out.push_back(std::numeric_limits<double>::quiet_NaN());
    else if (e.rmse_simulation > 0.0)
      out.push_back(v.rmse_simulation / e.rmse_simulation);
    else
      out.push_back(v.rmse_simulation > 0.0 ? std::numeric_limits<double>::infinity() : 1.0);
  }
  return out;
}

std::vector<std::string> GeneralisationWarnings(const DatasetMetrics& estimation,
                                                const DatasetMetrics& held_out,
                                                const std::string& held_out_name) {
  std::vector<std::string> out;
  const std::vector<double> r = FreeRunErrorRatios(estimation, held_out);
  for (std::size_t i = 0; i < r.size(); ++i)
    if (r[i] > kGeneralisationWarnRatio)
      out.push_back(fmt::format(
          "output '{}': the free-run RMSE on the {} data is {:.3g} times the one on the "
          "estimation data (more than {:g}): the model fits its own excitation better than the "
          "system",
          held_out.outputs[i].name, held_out_name, r[i], kGeneralisationWarnRatio));
  return out;
}

}  // namespace ugv
