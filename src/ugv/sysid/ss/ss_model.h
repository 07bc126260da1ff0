#pragma once
// A neural state-space model (ss_net.h) in the data's units: the network,
// the normalisation of inputs and outputs, the channels and the sample time;
// its free runs, its model file ("structure": "ss") and its plant.

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ugv/model/plant.h"
#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/ss/ss_net.h"

namespace ugv {

/// u_n = (u - mean) / scale, per channel.
struct SsScaling {
  Eigen::VectorXd u_mean, u_scale, y_mean, y_scale;
  /// Mean and standard deviation over every experiment (scale 1 for a constant channel).
  static SsScaling Of(const Dataset& data);
};

class SsModel {
 public:
  SsModel() = default;
  SsModel(SsNet net, SsScaling scaling, double sample_time_s, std::vector<Channel> inputs,
          std::vector<Channel> outputs);

  const SsNet& net() const { return net_; }
  SsNet& mutable_net() { return net_; }
  const SsScaling& scaling() const { return scaling_; }
  double sample_time_s() const { return ts_; }
  const std::vector<Channel>& inputs() const { return inputs_; }
  const std::vector<Channel>& outputs() const { return outputs_; }
  int window() const { return net_.shape().window; }

  /// Normalised records of an experiment.
  Eigen::MatrixXd NormaliseU(const Eigen::MatrixXd& u) const;
  Eigen::MatrixXd NormaliseY(const Eigen::MatrixXd& y) const;
  /// Free run of an experiment: the encoder reads its first `window` samples
  /// (returned as measured, not predicted), then the model runs on the inputs
  /// alone. An experiment no longer than the window is returned as measured.
  Eigen::MatrixXd Simulate(const Experiment& e) const;
  /// Free runs of B windows of normalised records at once: starts[b] indexes
  /// record recs[b]; T outputs each (normalised), as T matrices ny x B.
  std::vector<Eigen::MatrixXd> SimulateNormalised(
      const std::vector<std::pair<const Eigen::MatrixXd*, const Eigen::MatrixXd*>>& recs,
      const std::vector<Eigen::Index>& starts, Eigen::Index steps) const;

  /// "ss continuous, 3 states, 16/0/16 units (a = 0.25)".
  std::string Describe() const;
  nlohmann::json ToJson(const nlohmann::json& provenance) const;
  /// Reads ToJson's output (header checked by the caller); throws InputError
  /// naming `where` and the field for anything malformed.
  static SsModel FromJson(const nlohmann::json& j, const std::string& where);

 private:
  SsNet net_;
  SsScaling scaling_;
  double ts_ = 0.0;
  std::vector<Channel> inputs_, outputs_;
};

/// The model as the simulator's plant (2 x 2: PWM in us, wheel speeds in
/// rad/s): at rest, the encoder's window is zero inputs and outputs.
class SsPlant final : public PlantModel {
 public:
  /// Throws InputError unless the channels are a plant's.
  explicit SsPlant(SsModel model);
  double sample_time_s() const override { return model_.sample_time_s(); }
  void Reset() override;
  WheelSpeeds Step(const PwmCommand& u) override;
  std::string Describe() const override { return model_.Describe(); }

 private:
  SsModel model_;
  Eigen::MatrixXd x_;
};

}  // namespace ugv
