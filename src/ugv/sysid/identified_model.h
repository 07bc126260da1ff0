#pragma once
// The one face of every identified model (ARX and NARX of every
// nonlinearity, grey box, and any family registered later; identify.h):
// what it is, how it runs on a dataset, how it is scored, saved and used as a
// plant. `ugv validate`, the model file loader, the simulator's plants and
// the reports of `ugv identify` see models only through it.

#include <Eigen/Core>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ugv/model/plant.h"
#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/metrics/metrics.h"
#include "ugv/sysid/metrics/residuals.h"

namespace ugv {

/// Where the free runs of an evaluation start.
enum class EvaluationStart {
  kData,       ///< from each experiment's first samples (unseen data)
  kEstimated,  ///< the model's own estimation data: where the fit started each
               ///< experiment (fitted initial states; models without: as kData)
};

/// One experiment run by a model, as its metrics score it.
struct ModelRuns {
  Eigen::MatrixXd
      predicted;  ///< one-step predictions (N x ny; an output-error model: its free run)
  Eigen::MatrixXd simulated;  ///< the free run (N x ny)
};

class IdentifiedModel {
 public:
  virtual ~IdentifiedModel() = default;
  virtual std::unique_ptr<IdentifiedModel> Clone() const = 0;

  /// The model file's "structure" ("arx", "narx", "greybox", ...).
  virtual std::string structure() const = 0;
  /// One line for reports ("narx wavenet 77/87 units, na=...").
  virtual std::string Describe() const = 0;
  /// Estimated parameters (the FPE's d).
  virtual int num_parameters() const = 0;
  virtual double sample_time_s() const = 0;
  virtual const std::vector<Channel>& inputs() const = 0;
  virtual const std::vector<Channel>& outputs() const = 0;
  /// Samples at the start of each experiment that are initial conditions
  /// taken from the data, not scored (a NARX's max_lag; 0 for a state model).
  virtual Eigen::Index initial_samples() const = 0;

  /// One experiment's predictions and free run.
  virtual ModelRuns Run(const Experiment& experiment) const = 0;
  /// Fits, errors and the bounded-free-run flags on every experiment of
  /// `data` (metrics.h). Throws InputError when the channels differ.
  virtual DatasetMetrics Evaluate(const Dataset& data,
                                  EvaluationStart start = EvaluationStart::kData) const = 0;
  /// The residuals the residual tests analyse: one-step errors, or the free
  /// run's for an output-error model.
  virtual std::vector<ResidualSegment> ResidualSegments(
      const Dataset& data, EvaluationStart start = EvaluationStart::kData) const = 0;
  /// Whether ResidualSegments are free-run errors (an output-error model).
  virtual bool residuals_of_free_run() const { return false; }

  /// The model file's JSON (model_file.h's header included), with
  /// `provenance` as its "provenance".
  virtual nlohmann::json ToJson(const nlohmann::json& provenance) const = 0;
  /// A plant at rest for the simulator. Throws InputError unless the channels
  /// are a plant's (CheckPlantChannels, model_file.h).
  virtual std::unique_ptr<PlantModel> MakePlant() const = 0;

  /// AnalyseResiduals (residuals.h) of ResidualSegments.
  ResidualAnalysis Residuals(const Dataset& data,
                             EvaluationStart start = EvaluationStart::kData) const;
  /// Writes ToJson(provenance) atomically (model_file.h WriteModelJson).
  void Save(const std::string& path,
            const nlohmann::json& provenance = nlohmann::json::object()) const;
};

}  // namespace ugv
