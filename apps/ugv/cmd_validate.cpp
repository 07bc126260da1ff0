// ugv validate: one-step and free-run fit of a saved model on a dataset, the
// residual analysis (MATLAB `resid`) and, with --plots, comparison and
// correlation plots (MATLAB `compare` / `resid` figures).

#include <fmt/format.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "command.h"
#include "data_flags.h"
#include "output_paths.h"
#include "sim_report.h"
#include "ugv/core/csv.h"
#include "ugv/core/error.h"
#include "ugv/core/files.h"
#include "ugv/sysid/data/data_source.h"
#include "ugv/sysid/identify.h"
#include "ugv/sysid/metrics/metrics.h"
#include "ugv/sysid/metrics/residuals.h"
#include "ugv/sysid/model_file.h"

namespace ugv::cli {
namespace {

struct Options {
  std::string model;
  DataFlags data;
  std::string plots_dir;
  bool json = false;
  bool allow_channel_rename = false;
};

// A name inside a single-quoted gnuplot string ('' is gnuplot's escaped quote).
std::string GpQuote(const std::string& s) {
  std::string out;
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out;
}

std::string UnitSuffix(const Channel& c) { return c.unit.empty() ? "" : " [" + c.unit + "]"; }

std::vector<double> Column(const Eigen::MatrixXd& m, Eigen::Index col) {
  std::vector<double> v(static_cast<std::size_t>(m.rows()));
  for (Eigen::Index t = 0; t < m.rows(); ++t) v[static_cast<std::size_t>(t)] = m(t, col);
  return v;
}

// Runs one gnuplot script writing `png`; records the PNG when gnuplot made it.
void Plot(const std::string& dir, const std::string& stem, const std::string& body,
          std::vector<std::string>& files) {
  const std::string png = stem + ".png";
  // Channel names such as omega_left_rad_s would otherwise turn into subscripts.
  const std::string script =
      PlotHeader() + "set termoption noenhanced\n" + fmt::format("set output '{}'\n", png) + body;
  if (RunGnuplot(dir, stem + ".gp", script)) files.push_back(dir + "/" + png);
}

// Per experiment and output: measured vs free-run simulated output against time
// (compare_<output>_<experiment>.{csv,png}).
void WriteComparePlots(const std::string& dir, const IdentifiedModel& model, const Dataset& data,
                       const std::string& role, std::vector<std::string>& files) {
  const Eigen::Index lag = model.initial_samples();
  for (const auto& x : data.experiments()) {
    const Eigen::Index n = x.samples() - lag;
    if (n <= 0) continue;
    const auto [pred, sim] = model.Run(x);
    std::vector<double> t_s(static_cast<std::size_t>(x.samples()));
    for (Eigen::Index k = 0; k < x.samples(); ++k)
      t_s[static_cast<std::size_t>(k)] =
          x.start_time_s + static_cast<double>(k) * data.sample_time_s();
    for (int i = 0; i < data.ny(); ++i) {
      const Channel& out = data.outputs()[static_cast<std::size_t>(i)];
      const std::string stem = "compare_" + SafeFileStem(out.name) + "_" + SafeFileStem(x.name);
      WriteCsv(dir + "/" + stem + ".csv", {"t_s", "measured", "simulated", "predicted"},
               {t_s, Column(x.y, i), Column(sim, i), Column(pred, i)});
      files.push_back(dir + "/" + stem + ".csv");
      // Scored as metrics.h scores it: the initial conditions are left out.
      const double fit = FitPercent(x.y.col(i).tail(n), sim.col(i).tail(n));
      const std::string fit_text =
          std::isfinite(fit) ? fmt::format("fit {:.2f} %", fit) : std::string("diverged");
      Plot(dir, stem,
           fmt::format("set title '{0}: measured vs free-run simulation, {1} experiment {2}'\n"
                       "set xlabel 't [s]'\nset ylabel '{0}{3}'\nset key top right\n"
                       "plot '{4}.csv' using 1:2 with lines lw 1.5 lc rgb '#333333' title "
                       "'measured', '{4}.csv' using 1:3 with lines lw 1.5 lc rgb '#1f77b4' title "
                       "'simulated ({5})'\n",
                       GpQuote(out.name), role, GpQuote(x.name), GpQuote(UnitSuffix(out)), stem,
                       fit_text),
           files);
    }
  }
}

// Per output: r_ee (resid_autocorr_<output>) and r_ue, one panel per input
// (resid_crosscorr_<output>), with the 99 % bounds.
void WriteResidualPlots(const std::string& dir, const ResidualAnalysis& r, const std::string& role,
                        std::vector<std::string>& files) {
  const int m = r.max_tau;
  for (const auto& o : r.outputs) {
    const std::string name = GpQuote(o.output.name);
    const std::string note = o.residual_zero_variance ? ", constant residual: reported as 0" : "";
    {
      std::vector<double> tau, upper(static_cast<std::size_t>(m + 1), r.bound_99),
          lower(static_cast<std::size_t>(m + 1), -r.bound_99);
      for (int k = 0; k <= m; ++k) tau.push_back(k);
      const std::string stem = "resid_autocorr_" + SafeFileStem(o.output.name);
      WriteCsv(dir + "/" + stem + ".csv", {"tau", "r_ee", "bound_99_upper", "bound_99_lower"},
               {tau,
                std::vector<double>(o.autocorrelation.data(),
                                    o.autocorrelation.data() + o.autocorrelation.size()),
                upper, lower});
      files.push_back(dir + "/" + stem + ".csv");
      Plot(dir, stem,
           fmt::format("set title 'residual autocorrelation of {0} ({1} data, N = {2}{3}): {4}'\n"
                       "set xlabel 'tau [samples]'\nset ylabel 'r_ee(tau)'\nset xrange [-0.5:{5}]\n"
                       "set key top right\n"
                       "plot '{6}.csv' using 1:2 with impulses lw 2 lc rgb '#1f77b4' title 'r_ee', "
                       "'{6}.csv' using 1:3 with lines dt 2 lc rgb '#d62728' title '99 % bound', "
                       "'{6}.csv' using 1:4 with lines dt 2 lc rgb '#d62728' notitle\n",
                       name, role, r.samples, note,
                       o.residual_zero_variance ? "no verdict"
                       : o.white                ? "white"
                                                : "not white",
                       m + 0.5, stem),
           files);
    }
    if (o.cross.empty()) continue;
    const std::size_t rows = static_cast<std::size_t>(2 * m + 1);
    std::vector<std::string> header = {"tau"};
    std::vector<std::vector<double>> cols(1);
    for (int k = -m; k <= m; ++k) cols[0].push_back(k);
    for (const auto& c : o.cross) {
      header.push_back("r_" + SafeFileStem(c.input.name));
      cols.emplace_back(c.r.data(), c.r.data() + c.r.size());
    }
    header.insert(header.end(), {"bound_99_upper", "bound_99_lower"});
    cols.emplace_back(rows, r.bound_99);
    cols.emplace_back(rows, -r.bound_99);
    const std::string stem = "resid_crosscorr_" + SafeFileStem(o.output.name);
    WriteCsv(dir + "/" + stem + ".csv", header, cols);
    files.push_back(dir + "/" + stem + ".csv");
    const std::size_t nu = o.cross.size();
    std::string body = fmt::format(
        "set multiplot layout {},1 title 'input-residual cross-correlation of {} ({} data, N = "
        "{}{}): {}'\nset xrange [{}:{}]\nset key top right\nset ylabel 'r_ue(tau)'\n",
        nu, name, role, r.samples, note,
        o.residual_zero_variance  ? "no verdict"
        : o.independent_of_inputs ? "independent of inputs"
                                  : "depends on inputs",
        -m - 0.5, m + 0.5);
    for (std::size_t k = 0; k < nu; ++k) {
      const CrossCorrelation& c = o.cross[k];
      if (k + 1 == nu) body += "set xlabel 'tau [samples] (> 0: input leads the residual)'\n";
      body += fmt::format(
          "plot '{0}.csv' using 1:{1} with impulses lw 2 lc rgb '#1f77b4' title 'r_ue, u = "
          "{2}{3}', "
          "'{0}.csv' using 1:{4} with lines dt 2 lc rgb '#d62728' title '99 % bound', "
          "'{0}.csv' using 1:{5} with lines dt 2 lc rgb '#d62728' notitle\n",
          stem, k + 2, GpQuote(c.input.name), c.input_zero_variance ? " (constant: 0)" : "", nu + 2,
          nu + 3);
    }
    body += "unset multiplot\n";
    Plot(dir, stem, body, files);
  }
}

int Run(Options& o) {
  CommandPaths()
      .Input("--model", o.model)
      .Dataset("--data", o.data.source.path)
      .Dataset("--val-data", o.data.source.val_path)
      .Output("--plots", o.plots_dir, OutputKind::kDirectoryOfFiles)
      .Check();
  const std::unique_ptr<IdentifiedModel> loaded = LoadIdentifiedModel(o.model);
  const IdentifiedModel& model = *loaded;
  DataSource source = o.data.Resolve();
  // A CSV / .mat file is read by the model's channel names unless told otherwise.
  const std::string ext = std::filesystem::path(source.path).extension().string();
  if (ext != ".yaml" && ext != ".yml") {
    if (source.inputs.empty())
      for (const auto& c : model.inputs()) source.inputs.push_back(c.name);
    if (source.outputs.empty())
      for (const auto& c : model.outputs()) source.outputs.push_back(c.name);
  }
  const RoleSplit data = LoadDataSource(source);
  CheckChannels(model.inputs(), model.outputs(), data.estimation, o.model, o.allow_channel_rename,
                "--allow-channel-rename");
  if (std::abs(data.estimation.sample_time_s() - model.sample_time_s()) >
      1e-9 * model.sample_time_s())
    throw InputError(fmt::format("{}: the model's sample time is {} s, the data's {} s", o.model,
                                 model.sample_time_s(), data.estimation.sample_time_s()));
  if (!o.plots_dir.empty()) EnsureOutputDirectory(o.plots_dir, "--plots");
  const DatasetMetrics est = model.Evaluate(data.estimation);
  const bool has_val = !data.validation.empty();
  DatasetMetrics val;
  if (has_val) val = model.Evaluate(data.validation);
  WarnAboutFit("validate", est, has_val ? &val : nullptr);
  RejectNonFiniteMetrics(est, "estimation", o.model);
  if (has_val) RejectNonFiniteMetrics(val, "validation", o.model);
  // Residuals of data the model was not fitted on say more about it; the
  // estimation data stands in only when there is nothing else.
  const std::string role = has_val ? "validation" : "estimation";
  const Dataset& analysed = has_val ? data.validation : data.estimation;
  const ResidualAnalysis resid = model.Residuals(analysed);
  std::vector<std::string> files;
  if (!o.plots_dir.empty()) {
    WriteComparePlots(o.plots_dir, model, analysed, role, files);
    WriteResidualPlots(o.plots_dir, resid, role, files);
  }
  if (o.json) {
    nlohmann::json residuals = ResidualsToJson(resid);
    residuals["data"] = role;
    nlohmann::json j = {
        {"estimation", MetricsToJson(est)},
        {"validation", has_val ? MetricsToJson(val) : nlohmann::json(nullptr)},
        {"free_run_error_ratio",
         has_val ? nlohmann::json(FreeRunErrorRatios(est, val)) : nlohmann::json(nullptr)},
        {"residuals", residuals},
        {"plots", files},
        {"model",
         {{"description", model.Describe()},
          {"structure", model.structure()},
          {"parameters", model.num_parameters()},
          {"file", o.model}}}};
    fmt::print("{}\n", j.dump(2));
  } else {
    fmt::print("{}\n", model.Describe());
    fmt::print("{}", FormatMetrics("estimation", est));
    if (has_val) fmt::print("{}", FormatMetrics("validation", val));
    fmt::print("{}", FormatResiduals("residuals, " + role + " data", resid));
    if (!o.plots_dir.empty()) fmt::print("plots: {} files in {}\n", files.size(), o.plots_dir);
  }
  return 0;
}

const bool kRegistered = RegisterCommand({
    "validate",
    "Report fits and residual analysis of a saved model on a dataset; optional plots",
    21,
    [](CLI::App& app) -> RunFn {
      auto o = std::make_shared<Options>();
      app.add_option("--model", o->model, "Model file written by `ugv identify`")->required();
      AddDataFlags(app, o->data);
      app.add_option("--plots", o->plots_dir,
                     "Write comparison and residual plots (PNG, with CSV data) into DIR")
          ->type_name("DIR");
      app.add_flag("--json", o->json, "Print one JSON object with the report on stdout");
      app.add_flag(
          "--allow-channel-rename", o->allow_channel_rename,
          "Accept data channels whose names or units differ from the model's (by position)");
      app.footer(
          "For a CSV / .mat file, --inputs and --outputs default to the model's channel names; "
          "the data's channels must match the model's in order, name and unit.");
      return [o]() { return Run(*o); };
    },
});

}  // namespace
}  // namespace ugv::cli
