#pragma once
// The digital twin as a PlantModel: the "real robot" at the controller's sample
// time. Outputs are what the encoders measure over each sample.

#include <cstdint>

#include "ugv/model/plant.h"
#include "ugv/model/twin.h"

namespace ugv {

class TwinPlant final : public PlantModel {
 public:
  TwinPlant(TwinParams params, std::uint64_t seed, double sample_time_s = 0.1, Pose2 start = {})
      : twin_(std::move(params), seed), sample_time_s_(sample_time_s), start_(start) {
    twin_.Reset(start_);
  }
  double sample_time_s() const override { return sample_time_s_; }
  void Reset() override { twin_.Reset(start_); }
  WheelSpeeds Step(const PwmCommand& u) override {
    twin_.Step(u.left_us, u.right_us, sample_time_s_);
    return twin_.sensors().encoder_speed;
  }
  std::string Describe() const override { return "digital twin"; }
  /// Ground truth and the full sensor set, for navigation and reports.
  const DevastatorTwin& twin() const { return twin_; }
  DevastatorTwin& mutable_twin() { return twin_; }

 private:
  DevastatorTwin twin_;
  double sample_time_s_;
  Pose2 start_;
};

}  // namespace ugv
