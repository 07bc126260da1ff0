#pragma once
// The ARX / NARX model families of Identify (identify.h): "arx" (least
// squares), "narx" (one nonlinearity: wavelet or sigmoid network, linear,
// polynomial; the polynomial structure searched unless fully given; orders
// searched unless given) and "auto" (the automatic choice between them,
// auto_select.h), and the IdentifiedModel of a NarxModel.

#include <memory>

#include "ugv/sysid/identify.h"
#include "ugv/sysid/narx/narx.h"

namespace ugv {

/// A NarxModel (ARX or NARX) as an IdentifiedModel: one-step predictions and
/// free runs from the first max_lag measured samples, scored with the held
/// free run too (metrics.h); one-step residuals.
class NarxIdentified final : public IdentifiedModel {
 public:
  explicit NarxIdentified(NarxModel model) : model_(std::move(model)) {}
  const NarxModel& narx() const { return model_; }

  std::unique_ptr<IdentifiedModel> Clone() const override;
  std::string structure() const override;
  std::string Describe() const override { return model_.Describe(); }
  int num_parameters() const override { return model_.num_parameters(); }
  double sample_time_s() const override { return model_.sample_time_s(); }
  const std::vector<Channel>& inputs() const override { return model_.inputs(); }
  const std::vector<Channel>& outputs() const override { return model_.outputs(); }
  Eigen::Index initial_samples() const override { return model_.layout().max_lag(); }
  ModelRuns Run(const Experiment& experiment) const override;
  DatasetMetrics Evaluate(const Dataset& data, EvaluationStart start) const override;
  std::vector<ResidualSegment> ResidualSegments(const Dataset& data,
                                                EvaluationStart start) const override;
  nlohmann::json ToJson(const nlohmann::json& provenance) const override;
  std::unique_ptr<PlantModel> MakePlant() const override;

 private:
  NarxModel model_;
};

std::shared_ptr<const ModelFamily> ArxFamily();
std::shared_ptr<const ModelFamily> NarxFamily();
std::shared_ptr<const ModelFamily> AutoFamily();

}  // namespace ugv
