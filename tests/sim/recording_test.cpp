// The recording protocol's plan (src/ugv/sim/recording.h).

#include "ugv/sim/recording.h"

#include <gtest/gtest.h>

#include <cmath>

#include "ugv/core/error.h"

namespace ugv {
namespace {

TEST(Recording, MaxPwmScalesEveryCommandOfTheSamePlan) {
  RecordingProtocol full;
  full.samples_per_experiment = 300;
  RecordingProtocol low = full;
  low.max_pwm_us = 8000.0;
  const auto a = PlanRecording(5, full), b = PlanRecording(5, low);
  ASSERT_EQ(a.size(), b.size());
  double largest = 0.0;
  for (std::size_t e = 0; e < a.size(); ++e) {
    ASSERT_EQ(a[e].pwm_us.size(), b[e].pwm_us.size());
    EXPECT_EQ(a[e].twin_seed, b[e].twin_seed);
    for (std::size_t k = 0; k < a[e].pwm_us.size(); ++k) {
      EXPECT_EQ(b[e].pwm_us[k].first, std::round(a[e].pwm_us[k].first * 0.4));
      EXPECT_EQ(b[e].pwm_us[k].second, std::round(a[e].pwm_us[k].second * 0.4));
      largest =
          std::max({largest, std::fabs(b[e].pwm_us[k].first), std::fabs(b[e].pwm_us[k].second)});
    }
  }
  EXPECT_LE(largest, 8000.0);
  EXPECT_GT(largest, 7000.0);  // the protocol reaches full scale, so the scaled one nearly 8000
}

TEST(Recording, MaxPwmOutsideTheRangeIsRefused) {
  RecordingProtocol p;
  p.max_pwm_us = 0.0;
  EXPECT_THROW(PlanRecording(1, p), InputError);
  p.max_pwm_us = 25000.0;
  EXPECT_THROW(PlanRecording(1, p), InputError);
}

}  // namespace
}  // namespace ugv
