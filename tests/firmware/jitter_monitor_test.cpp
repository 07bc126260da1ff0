// The timing statistics of the real-time pair (jitter_monitor.h).

#include "ugv/firmware/jitter_monitor.h"

#include <gtest/gtest.h>

namespace ugv::firmware {
namespace {

TEST(JitterMonitor, TheFirstWakeEndsNoPeriod) {
  JitterMonitor j;
  j.SensingWoke(1'000'000, 10'000);
  j.ActuationWoke(1'000'000);
  EXPECT_EQ(j.sensing_jitter().samples, 0u);
  EXPECT_EQ(j.sensing_jitter().p50_us, 0.0);
  EXPECT_EQ(j.actuation_max_period_us(), 0.0);
}

TEST(JitterMonitor, PercentilesAreUpperEdgesOfTenMicrosecondBins) {
  JitterMonitor j;
  std::int64_t t = 1'000'000;
  j.SensingWoke(t, 10'000);
  // 98 exact periods (bin 0), one 25 µs late (bin 2), one 1234 µs early (bin 123).
  for (int i = 0; i < 98; ++i) j.SensingWoke(t += 10'000, 10'000);
  j.SensingWoke(t += 10'025, 10'000);
  j.SensingWoke(t += 10'000 - 1234, 10'000);
  const JitterStats s = j.sensing_jitter();
  EXPECT_EQ(s.samples, 100u);
  EXPECT_EQ(s.p50_us, 10.0);
  EXPECT_EQ(s.p99_us, 30.0);
  EXPECT_EQ(s.max_us, 1234.0);
}

TEST(JitterMonitor, AHugeDeviationLandsInTheLastBin) {
  JitterMonitor j;
  j.SensingWoke(1'000'000, 10'000);
  j.SensingWoke(1'000'000 + 10'000 + 10 * static_cast<std::int64_t>(kJitterBins) * 10, 10'000);
  const JitterStats s = j.sensing_jitter();
  EXPECT_EQ(s.samples, 1u);
  EXPECT_EQ(s.p99_us, static_cast<double>(kJitterBins) * 10.0);
}

TEST(JitterMonitor, TheLongestActuationPeriodIsKept) {
  JitterMonitor j;
  j.ActuationWoke(1'000'000);
  j.ActuationWoke(1'010'000);
  j.ActuationWoke(1'032'000);
  j.ActuationWoke(1'042'000);
  EXPECT_EQ(j.actuation_max_period_us(), 22'000.0);
}

TEST(JitterMonitor, ResetClearsTheStatisticsOfBothTasks) {
  JitterMonitor j;
  j.SensingWoke(1'000'000, 10'000);
  j.SensingWoke(1'020'000, 10'000);
  j.ActuationWoke(1'000'000);
  j.ActuationWoke(1'020'000);
  j.Reset();
  EXPECT_EQ(j.sensing_jitter().samples, 0u);
  EXPECT_EQ(j.sensing_jitter().max_us, 0.0);
  EXPECT_EQ(j.actuation_max_period_us(), 0.0);
  // The wakes are still known: the next one ends a period.
  j.SensingWoke(1'030'000, 10'000);
  EXPECT_EQ(j.sensing_jitter().samples, 1u);
}

TEST(JitterMonitor, ForgottenWakesEndNoPeriodButTheStatisticsStay) {
  JitterMonitor j;
  j.SensingWoke(1'000'000, 10'000);
  j.SensingWoke(1'010'500, 10'000);
  j.ActuationWoke(1'000'000);
  j.ActuationWoke(1'010'000);
  j.ForgetWakes();
  j.SensingWoke(9'000'000, 10'000);  // a restart much later: no 8 s period
  j.ActuationWoke(9'000'000);
  EXPECT_EQ(j.sensing_jitter().samples, 1u);
  EXPECT_EQ(j.sensing_jitter().max_us, 500.0);
  EXPECT_EQ(j.actuation_max_period_us(), 10'000.0);
}

}  // namespace
}  // namespace ugv::firmware
