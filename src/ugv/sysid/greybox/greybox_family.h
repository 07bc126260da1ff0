#pragma once
// The grey-box model family of Identify (identify.h): a registered structure
// (greybox_registry.h) fitted by simulation error (greybox_fit.h), and the
// IdentifiedModel of a GreyboxModel.

#include <memory>

#include "ugv/sysid/greybox/greybox.h"
#include "ugv/sysid/identify.h"

namespace ugv {

/// A GreyboxModel as an IdentifiedModel: an output-error model, so its
/// prediction is its free run, no sample is an initial condition, and its
/// residuals are the free run's. On its estimation data (EvaluationStart::
/// kEstimated) the runs start from the states the fit estimated.
class GreyboxIdentified final : public IdentifiedModel {
 public:
  explicit GreyboxIdentified(GreyboxModel model) : model_(std::move(model)) {}
  const GreyboxModel& greybox() const { return model_; }

  std::unique_ptr<IdentifiedModel> Clone() const override;
  std::string structure() const override { return "greybox"; }
  std::string Describe() const override { return model_.Describe(); }
  int num_parameters() const override { return model_.num_free(); }
  double sample_time_s() const override { return model_.sample_time_s(); }
  const std::vector<Channel>& inputs() const override { return model_.inputs(); }
  const std::vector<Channel>& outputs() const override { return model_.outputs(); }
  Eigen::Index initial_samples() const override { return 0; }
  ModelRuns Run(const Experiment& experiment) const override;
  DatasetMetrics Evaluate(const Dataset& data, EvaluationStart start) const override;
  std::vector<ResidualSegment> ResidualSegments(const Dataset& data,
                                                EvaluationStart start) const override;
  bool residuals_of_free_run() const override { return true; }
  nlohmann::json ToJson(const nlohmann::json& provenance) const override;
  std::unique_ptr<PlantModel> MakePlant() const override;

 private:
  GreyboxModel model_;
};

std::shared_ptr<const ModelFamily> GreyboxFamily();

}  // namespace ugv
