#pragma once
// The neural state-space model family of Identify (identify.h), "ss": a
// latent-state model x(k+1) = F(x, u), y = h(x) with an encoder for the
// initial state (ss_net.h), fitted by the truncated simulation loss
// (ss_fit.h); and the IdentifiedModel of an SsModel.

#include <memory>

#include "ugv/sysid/identify.h"
#include "ugv/sysid/ss/ss_fit.h"
#include "ugv/sysid/ss/ss_model.h"

namespace ugv {

/// An SsModel as an IdentifiedModel: an output-error model whose first
/// `window` samples of each experiment are the encoder's (not scored).
class SsIdentified final : public IdentifiedModel {
 public:
  explicit SsIdentified(SsModel model) : model_(std::move(model)) {}
  const SsModel& ss() const { return model_; }

  std::unique_ptr<IdentifiedModel> Clone() const override;
  std::string structure() const override { return "ss"; }
  std::string Describe() const override { return model_.Describe(); }
  int num_parameters() const override { return model_.net().num_free(); }
  double sample_time_s() const override { return model_.sample_time_s(); }
  const std::vector<Channel>& inputs() const override { return model_.inputs(); }
  const std::vector<Channel>& outputs() const override { return model_.outputs(); }
  Eigen::Index initial_samples() const override { return model_.window(); }
  ModelRuns Run(const Experiment& experiment) const override;
  DatasetMetrics Evaluate(const Dataset& data, EvaluationStart start) const override;
  std::vector<ResidualSegment> ResidualSegments(const Dataset& data,
                                                EvaluationStart start) const override;
  bool residuals_of_free_run() const override { return true; }
  nlohmann::json ToJson(const nlohmann::json& provenance) const override;
  std::unique_ptr<PlantModel> MakePlant() const override;

 private:
  std::vector<Eigen::MatrixXd> FreeRuns(const Dataset& data) const;
  SsModel model_;
};

std::shared_ptr<const ModelFamily> StateSpaceFamily();

/// The family's fit options at its defaults, with the common options (seed,
/// threads) taken from `common` (the automatic choice's candidate).
SsFitOptions SsDefaultFitOptions(const OptionValues& common, const IdentifyRequest& r);
/// What Identify receives for a fitted model.
FamilyFit SsFamilyFit(SsModel model, const SsFitSummary& s, const SsFitOptions& f);

}  // namespace ugv
