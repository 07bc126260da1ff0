#pragma once
// Grey-box models in the versioned model file (model_file.h; format in
// docs/identification.md), their scores on data, and the plant:
//
//   {"format": "ugv-sysid-model", "version": 1, "structure": "greybox",
//    "greybox": NAME (a hybrid: "BASE+residualH", hybrid.h),
//    "sample_time_s", "inputs", "outputs", "substeps",
//    "initial_states": "fixed" | "data" | "fit", ["fixed_initial_state": [..]],
//    "states": [{name, unit}]                                   (informative),
//    "parameters": [{"name", "unit", "value", "lower", "upper", "fixed",
//                    ["std_dev", "ci95": [lo, hi]]}],   (null bound: infinite)
//    "estimate": {...}, "provenance": {...}                     (informative)}
//
// Reading refuses an unknown structure, a parameter the structure does not
// have or one it lacks, and a value outside its bounds, naming the file and
// the parameter.

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ugv/model/plant.h"
#include "ugv/sysid/greybox/greybox.h"
#include "ugv/sysid/metrics/metrics.h"
#include "ugv/sysid/metrics/residuals.h"

namespace ugv {

nlohmann::json GreyboxToJson(const GreyboxModel& model,
                             const nlohmann::json& provenance = nlohmann::json::object());
GreyboxModel GreyboxFromJson(const nlohmann::json& j, const std::string& where);
/// Atomic write (model_file.h WriteModelJson).
void SaveGreyboxModel(const std::string& path, const GreyboxModel& model,
                      const nlohmann::json& provenance = nlohmann::json::object());
GreyboxModel LoadGreyboxModel(const std::string& path);

/// 95 % interval of parameter k from the estimate: value -+ t_{0.975, dof} std_dev
/// (NaN, NaN without a standard deviation).
std::pair<double, double> GreyboxInterval(const GreyboxModel& model, std::size_t k);

/// Where the free runs of an evaluation start.
enum class GreyboxStart {
  kData,       ///< unseen data: GreyboxModel::InitialState of each experiment
  kEstimated,  ///< the estimation data of the model: GreyboxModel::FitStartState
};
/// Free runs of every experiment from its initial state.
std::vector<Eigen::MatrixXd> GreyboxFreeRuns(const GreyboxModel& model, const Dataset& data,
                                             GreyboxStart start = GreyboxStart::kData);
/// The metrics of metrics.h (the prediction of an output-error model is its
/// free run; no sample is left out: the initial state is not a measured
/// output). Throws InputError when the channel counts differ.
DatasetMetrics EvaluateGreybox(const GreyboxModel& model, const Dataset& data,
                               GreyboxStart start = GreyboxStart::kData);
/// Residuals y - yhat of the free runs for the residual tests (residuals.h).
std::vector<ResidualSegment> GreyboxResidualSegments(const GreyboxModel& model, const Dataset& data,
                                                     GreyboxStart start = GreyboxStart::kData);

/// Throws InputError unless the model's channels are the data's (as
/// CheckModelChannels of model_file.h).
void CheckGreyboxChannels(const GreyboxModel& model, const Dataset& data, const std::string& where,
                          bool allow_rename,
                          const std::string& rename_hint = "allow renaming the channels");

/// A 2-input/2-output grey-box model (PWM left/right -> wheel speeds) as a
/// PlantModel: Step(u) holds u over one sample (greybox.h). Reset: the fixed
/// initial state (at rest).
class GreyboxPlant final : public PlantModel {
 public:
  /// Throws InputError unless the channels are (left, right) PWM in us and
  /// wheel speeds in rad/s (as ModelPlant).
  explicit GreyboxPlant(GreyboxModel model);
  double sample_time_s() const override { return model_.sample_time_s(); }
  void Reset() override;
  WheelSpeeds Step(const PwmCommand& u) override;
  std::string Describe() const override { return model_.Describe(); }
  const GreyboxModel& model() const { return model_; }

 private:
  GreyboxModel model_;
  Eigen::VectorXd p_;
  std::array<double, kGreyboxMaxStates> x_{};
};

}  // namespace ugv
