// ugv validate: one-step and free-run fit of a saved model on a dataset.

#include <fmt/format.h>

#include <memory>
#include <nlohmann/json.hpp>

#include "command.h"
#include "ugv/core/error.h"
#include "ugv/sysid/data_source.h"
#include "ugv/sysid/metrics.h"
#include "ugv/sysid/model_file.h"

namespace ugv::cli {
namespace {

struct Options {
  std::string model;
  DataSource data;
  std::string inputs, outputs, val_inputs, val_outputs;
  bool json = false;
};

int Run(Options& o) {
  o.data.inputs = SplitList(o.inputs);
  o.data.outputs = SplitList(o.outputs);
  o.data.val_inputs = SplitList(o.val_inputs);
  o.data.val_outputs = SplitList(o.val_outputs);
  const NarxModel model = LoadModel(o.model);
  const RoleSplit data = LoadDataSource(o.data);
  if (std::abs(data.estimation.sample_time_s() - model.sample_time_s()) >
      1e-9 * model.sample_time_s())
    throw InputError(fmt::format("{}: the model's sample time is {} s, the data's {} s", o.model,
                                 model.sample_time_s(), data.estimation.sample_time_s()));
  const DatasetMetrics est = EvaluateModel(model, data.estimation);
  const bool has_val = !data.validation.empty();
  DatasetMetrics val;
  if (has_val) val = EvaluateModel(model, data.validation);
  if (o.json) {
    nlohmann::json j = {{"estimation", MetricsToJson(est)},
                        {"validation", has_val ? MetricsToJson(val) : nlohmann::json(nullptr)},
                        {"model",
                         {{"description", model.Describe()},
                          {"structure", model.structure() == ModelStructure::kArx ? "arx" : "narx"},
                          {"parameters", model.num_parameters()},
                          {"file", o.model}}}};
    fmt::print("{}\n", j.dump(2));
  } else {
    fmt::print("{}\n", model.Describe());
    fmt::print("{}", FormatMetrics("estimation", est));
    if (has_val) fmt::print("{}", FormatMetrics("validation", val));
  }
  return 0;
}

const bool kRegistered = RegisterCommand({
    "validate",
    "Report one-step and free-run fits of a saved model on a dataset",
    21,
    [](CLI::App& app) -> RunFn {
      auto o = std::make_shared<Options>();
      app.add_option("--model", o->model, "Model file written by `ugv identify`")->required();
      app.add_option("--data", o->data.path, "dataset.yaml manifest, or a CSV / .mat file")
          ->required();
      app.add_option("--inputs", o->inputs, "Input columns COL[,COL] (CSV / .mat)");
      app.add_option("--outputs", o->outputs, "Output columns COL[,COL] (CSV / .mat)");
      app.add_option("--ts", o->data.sample_time_s, "Sample time in seconds (CSV / .mat)");
      app.add_option("--val-data", o->data.val_path,
                     "Validation file (may be the --data file with other columns)");
      app.add_option("--val-inputs", o->val_inputs, "Validation input columns (default: --inputs)");
      app.add_option("--val-outputs", o->val_outputs,
                     "Validation output columns (default: --outputs)");
      app.add_flag("--json", o->json, "Print one JSON object with the report on stdout");
      return [o]() { return Run(*o); };
    },
});

}  // namespace
}  // namespace ugv::cli
