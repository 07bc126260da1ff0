// ugv identify: estimate an ARX or NARX model from a dataset and save it.

#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>

#include "command.h"
#include "ugv/core/error.h"
#include "ugv/sysid/data_source.h"
#include "ugv/sysid/fit.h"
#include "ugv/sysid/metrics.h"
#include "ugv/sysid/model_file.h"
#include "ugv/sysid/order_selection.h"

namespace ugv::cli {
namespace {

std::atomic<bool> g_interrupt{false};
extern "C" void OnSigint(int) { g_interrupt.store(true); }

struct Options {
  DataSource data;
  std::string inputs, outputs, val_inputs, val_outputs;
  std::string model = "narx";
  std::string nonlinearity = "wavenet";
  std::string units, na, nb, nk;
  std::string preset;
  std::string focus = "prediction";
  std::uint64_t seed = 1;
  int max_iterations = 25;
  int max_units = 60;
  int threads = 2;
  std::string out;
  bool json = false;
};

nlohmann::json OrdersJson(const NarxOrders& o) {
  auto m = [](const Eigen::MatrixXi& x) {
    nlohmann::json j = nlohmann::json::array();
    for (Eigen::Index r = 0; r < x.rows(); ++r) {
      nlohmann::json row = nlohmann::json::array();
      for (Eigen::Index c = 0; c < x.cols(); ++c) row.push_back(x(r, c));
      j.push_back(row);
    }
    return j;
  };
  return {{"na", m(o.na)}, {"nb", m(o.nb)}, {"nk", m(o.nk)}};
}

int Run(Options& o, const std::string& command_line) {
  o.data.inputs = SplitList(o.inputs);
  o.data.outputs = SplitList(o.outputs);
  o.data.val_inputs = SplitList(o.val_inputs);
  o.data.val_outputs = SplitList(o.val_outputs);
  if (o.model != "arx" && o.model != "narx")
    throw InputError(fmt::format("--model: '{}' is not one of arx, narx", o.model));
  if (!o.preset.empty() && o.preset != "thesis")
    throw InputError(fmt::format("--preset: '{}' is unknown (presets: thesis)", o.preset));
  if (!o.preset.empty() && o.model == "arx")
    throw InputError("--preset thesis is a NARX model; drop --model arx");
  const RoleSplit data = LoadDataSource(o.data);
  const Dataset& est = data.estimation;
  const int ny = est.ny(), nu = est.nu();

  NarxFitOptions fit;
  fit.nonlinearity = ParseNonlinearityType(o.nonlinearity);
  fit.focus = ParseFocus(o.focus);
  fit.seed = o.seed;
  fit.max_iterations = o.max_iterations;
  fit.max_units = o.max_units;
  fit.threads = o.threads;
  fit.interrupt = &g_interrupt;
  OrderSearch search;
  if (!o.na.empty()) search.na = ParseOrderMatrix(ParseIntList(o.na, "--na"), ny, ny, "--na");
  if (!o.nb.empty()) search.nb = ParseOrderMatrix(ParseIntList(o.nb, "--nb"), ny, nu, "--nb");
  if (!o.nk.empty()) search.nk = ParseOrderMatrix(ParseIntList(o.nk, "--nk"), ny, nu, "--nk");
  if (!o.units.empty()) fit.units = ParseIntList(o.units, "--units");
  if (o.preset == "thesis") {
    if (ny != 2 || nu != 2)
      throw InputError(fmt::format(
          "--preset thesis needs 2 inputs and 2 outputs, the data has {} and {}", nu, ny));
    const NarxOrders t = NarxOrders::ThesisPreset();
    if (!search.na) search.na = t.na;
    if (!search.nb) search.nb = t.nb;
    if (!search.nk) search.nk = t.nk;
    if (o.units.empty()) fit.units = {77, 87};
    if (o.nonlinearity != "wavenet")
      throw InputError("--preset thesis uses wavenet; drop --nonlinearity");
  }

  // Progress only on a terminal, so that pipes and --json stay clean.
  const bool tty = isatty(fileno(stderr)) != 0;
  std::mutex print_mutex;
  if (tty)
    fit.progress = [&](const FitProgress& p) {
      std::lock_guard<std::mutex> lock(print_mutex);
      std::fprintf(stderr, "\r  output %d: %-6s %4d  cost %-12.6g (Ctrl-C keeps the best so far)",
                   p.output + 1, p.stage.c_str(), p.iteration, p.cost);
      std::fflush(stderr);
    };
  g_interrupt.store(false);
  auto previous = std::signal(SIGINT, OnSigint);

  const ModelStructure structure = o.model == "arx" ? ModelStructure::kArx : ModelStructure::kNarx;
  NarxOrders orders;
  std::vector<OrderScore> order_table;
  if (search.na && search.nb && search.nk) {
    orders = {*search.na, *search.nb, *search.nk};
  } else {
    if (tty) std::fprintf(stderr, "  choosing orders on held-out estimation data...\n");
    orders = SelectOrders(est, structure, fit, search, &order_table);
  }
  FitSummary summary;
  const auto start = std::chrono::steady_clock::now();
  NarxModel model =
      structure == ModelStructure::kArx ? FitArx(est, orders) : FitNarx(est, orders, fit, &summary);
  const double fit_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::signal(SIGINT, previous);
  if (tty) std::fprintf(stderr, "\r%90s\r", "");

  const DatasetMetrics est_metrics = EvaluateModel(model, est);
  const bool has_val = !data.validation.empty();
  DatasetMetrics val_metrics;
  if (has_val) val_metrics = EvaluateModel(model, data.validation);

  nlohmann::json summary_json = {{"structure", o.model},
                                 {"description", model.Describe()},
                                 {"orders", OrdersJson(model.orders())},
                                 {"parameters", model.num_parameters()},
                                 {"sample_time_s", model.sample_time_s()}};
  if (structure == ModelStructure::kNarx) {
    summary_json["nonlinearity"] = ToString(fit.nonlinearity);
    summary_json["units"] = summary.units;
    summary_json["focus"] = ToString(fit.focus);
    summary_json["seed"] = o.seed;
    summary_json["termination"] = summary.termination;
    summary_json["iterations"] = summary.iterations;
    summary_json["interrupted"] = summary.interrupted;
  }
  if (!order_table.empty()) {
    nlohmann::json t = nlohmann::json::array();
    for (const auto& s : order_table)
      t.push_back({{"orders", OrdersJson(s.orders)}, {"holdout_fit_pct", s.holdout_fit_pct}});
    summary_json["order_search"] = t;
  }
  nlohmann::json provenance = {{"command", command_line},
                               {"data", o.data.path},
                               {"fit_time_s", fit_time_s},
                               {"summary", summary_json},
                               {"estimation", MetricsToJson(est_metrics)}};
  if (has_val) provenance["validation"] = MetricsToJson(val_metrics);
  // Timing differs between runs; leave it out of the file so that the same
  // command and seed reproduce the file byte for byte.
  provenance.erase("fit_time_s");
  SaveModel(o.out, model, provenance);

  if (o.json) {
    nlohmann::json j = {
        {"estimation", MetricsToJson(est_metrics)},
        {"validation", has_val ? MetricsToJson(val_metrics) : nlohmann::json(nullptr)},
        {"model", summary_json},
        {"fit_time_s", fit_time_s}};
    fmt::print("{}\n", j.dump(2));
  } else {
    fmt::print("{}\n", model.Describe());
    if (structure == ModelStructure::kNarx)
      for (std::size_t g = 0; g < summary.termination.size(); ++g)
        fmt::print("  refinement {}: {} iterations, cost {:.6g} -> {:.6g}: {}\n", g + 1,
                   summary.iterations[g], summary.initial_cost[g], summary.final_cost[g],
                   summary.termination[g]);
    if (summary.interrupted) fmt::print("  interrupted: saved the best model so far\n");
    fmt::print("{}", FormatMetrics("estimation", est_metrics));
    if (has_val) fmt::print("{}", FormatMetrics("validation", val_metrics));
    fmt::print("fit time {:.2f} s; model written to {}\n", fit_time_s, o.out);
  }
  return 0;
}

void AddDataOptions(CLI::App& app, Options& o) {
  app.add_option("--data", o.data.path, "dataset.yaml manifest, or a CSV / .mat file")->required();
  app.add_option("--inputs", o.inputs, "Input columns COL[,COL] (CSV / .mat)");
  app.add_option("--outputs", o.outputs, "Output columns COL[,COL] (CSV / .mat)");
  app.add_option("--ts", o.data.sample_time_s, "Sample time in seconds (CSV / .mat)");
  app.add_option("--val-data", o.data.val_path,
                 "Validation file (may be the --data file with other columns)");
  app.add_option("--val-inputs", o.val_inputs, "Validation input columns (default: --inputs)");
  app.add_option("--val-outputs", o.val_outputs, "Validation output columns (default: --outputs)");
}

const bool kRegistered = RegisterCommand({
    "identify",
    "Identify an ARX or NARX model (wavelet / sigmoid network / linear) and save it",
    20,
    [](CLI::App& app) -> RunFn {
      auto o = std::make_shared<Options>();
      AddDataOptions(app, *o);
      app.add_option("--model", o->model, "arx or narx")->capture_default_str();
      app.add_option("--nonlinearity", o->nonlinearity, "wavenet, sigmoidnet or linear")
          ->capture_default_str();
      app.add_option("--units", o->units,
                     "Units N[,N] per output (default: chosen on held-out estimation data)");
      app.add_option("--na", o->na, "Output orders: one value or ny*ny values, row-major");
      app.add_option("--nb", o->nb, "Input orders: one value or ny*nu values, row-major");
      app.add_option("--nk", o->nk, "Input delays: one value or ny*nu values, row-major");
      app.add_option("--preset", o->preset,
                     "thesis: na=[1 0;0 1] nb=[2 2;2 2] nk=[1 0;0 1], wavenet 77/87 units");
      app.add_option("--focus", o->focus, "prediction or simulation")->capture_default_str();
      app.add_option("--seed", o->seed, "Seed of the initialisation")->capture_default_str();
      app.add_option("--max-iterations", o->max_iterations,
                     "Levenberg-Marquardt iterations (0: none)")
          ->capture_default_str()
          ->check(CLI::Range(0, 10000));
      app.add_option("--max-units", o->max_units, "Bound of the unit-count search")
          ->capture_default_str()
          ->check(CLI::Range(1, 2000));
      app.add_option("--threads", o->threads, "Outputs fitted in parallel")
          ->capture_default_str()
          ->check(CLI::Range(1, 64));
      app.add_option("--out", o->out, "Model file to write (JSON)")->required();
      app.add_flag("--json", o->json, "Print one JSON object with the fit report on stdout");
      return [o, &app]() {
        std::string line = "ugv identify";
        for (const auto* opt : app.get_options()) {
          // --json only changes what is printed, not the model: leave it out
          // so that the recorded command is the same with or without it.
          if (opt->get_name() == "--help" || opt->get_name() == "--json" || opt->count() == 0)
            continue;
          line += " " + opt->get_name();
          for (const auto& r : opt->results()) line += " " + r;
        }
        return Run(*o, line);
      };
    },
});

}  // namespace
}  // namespace ugv::cli
