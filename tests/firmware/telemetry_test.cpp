// Telemetry (telemetry.h): which messages each tick sends, with what in them,
// and the schedule.

#include "ugv/firmware/telemetry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "fakes.h"

namespace ugv::firmware {
namespace {

namespace mav = ugv::mavlink;
using testing::RecordingSink;

constexpr std::int64_t kPeriodUs = 20'000;  // 50 Hz

SystemFlags AllGood() {
  SystemFlags f;
  f.storage_mounted = f.encoders_online = f.imu_online = f.magnetometer_online = true;
  f.magnetometer_calibrated = f.pwm_active = f.logger_running = true;
  return f;
}

TelemetrySnapshot WithSample() {
  TelemetrySnapshot snap;
  snap.flags = AllGood();
  snap.state = FsmState::kSafe;
  snap.sensors.seq = 7;
  snap.sensors.time_us = 123'456;
  snap.sensors.imu.accel_m_s2[2] = 9.81;
  snap.sensors.imu.gyro_rad_s[2] = 0.5;
  snap.sensors.mag.field_ut[0] = 25.0;
  snap.sensors.encoders.left_counts = 1000;
  snap.sensors.encoders.right_counts = -500;
  snap.sensors.encoders.counts_per_rev = 4000;
  snap.sensors.mag_calibrated = true;
  snap.sensors.mag_heading_rad = 1.25;
  snap.sensors.mag_cal_x_ut = 3;
  snap.sensors.mag_cal_y_ut = -4;
  snap.actuation.pwm_left_us = -20000;
  snap.actuation.pwm_right_us = 1234.4;
  snap.uptime_us = 5'000'000'000;  // beyond 32 bits
  return snap;
}

std::vector<std::uint32_t> Ids(const RecordingSink& sink) {
  std::vector<std::uint32_t> ids;
  for (const auto& m : sink.messages)
    ids.push_back(std::visit([](const auto& x) { return x.kId; }, m));
  return ids;
}

TEST(Telemetry, TheFirstTickIsDueAtItsTimeAndTheNextOnePeriodLater) {
  Telemetry t(50.0, 0.025);
  t.Restart(1'000'000);
  EXPECT_FALSE(t.due(999'999));
  EXPECT_TRUE(t.due(1'000'000));
  RecordingSink sink;
  t.Tick(1'000'500, WithSample(), sink);
  EXPECT_EQ(t.next_us(), 1'000'000 + kPeriodUs) << "on the schedule, not from the late tick";
  EXPECT_FALSE(t.due(1'019'999));
}

TEST(Telemetry, AfterALongStallTheScheduleRestartsInsteadOfBursting) {
  Telemetry t(50.0, 0.025);
  t.Restart(0);
  RecordingSink sink;
  t.Tick(11 * kPeriodUs + 1, WithSample(), sink);
  EXPECT_EQ(t.next_us(), 12 * kPeriodUs + 1);
}

TEST(Telemetry, WithoutASampleOnlyHeartbeatAndStatusGoOut) {
  Telemetry t(50.0, 0.025);
  t.Restart(0);
  RecordingSink sink;
  TelemetrySnapshot snap;
  t.Tick(0, snap, sink);
  EXPECT_EQ(Ids(sink), (std::vector<std::uint32_t>{mav::Heartbeat::kId, mav::SysStatus::kId}));
  sink.messages.clear();
  t.Tick(kPeriodUs, snap, sink);
  EXPECT_TRUE(sink.messages.empty());
}

TEST(Telemetry, HeartbeatOnceASecondServoOutputTenTimesTheSampleEveryTick) {
  Telemetry t(50.0, 0.025);
  t.Restart(0);
  RecordingSink sink;
  const TelemetrySnapshot snap = WithSample();
  const std::vector<std::uint32_t> sample = {mav::HighresImu::kId, mav::WheelDistance::kId,
                                             mav::UgvMagHeading::kId};
  for (int tick = 0; tick <= 50; ++tick) {
    sink.messages.clear();
    t.Tick(tick * kPeriodUs, snap, sink);
    std::vector<std::uint32_t> expected;
    if (tick % 50 == 0) expected = {mav::Heartbeat::kId, mav::SysStatus::kId};
    expected.insert(expected.end(), sample.begin(), sample.end());
    if (tick % 5 == 0) expected.push_back(mav::ServoOutputRaw::kId);
    EXPECT_EQ(Ids(sink), expected) << "tick " << tick;
  }
}

TEST(Telemetry, TheHeartbeatCarriesStateArmingAndMode) {
  struct Case {
    FsmState state;
    bool armed;
    std::uint8_t base_mode, system_status;
  };
  const std::uint8_t custom = mav::kModeFlagCustomModeEnabled;
  for (const Case& c : {
           Case{FsmState::kRunAuto, true,
                std::uint8_t(custom | mav::kModeFlagSafetyArmed | mav::kModeFlagAutoEnabled),
                mav::kMavStateActive},
           Case{FsmState::kRunManual, false,
                std::uint8_t(custom | mav::kModeFlagManualInputEnabled), mav::kMavStateActive},
           Case{FsmState::kSafe, false, custom, mav::kMavStateStandby},
           Case{FsmState::kCalibrating, false, custom, mav::kMavStateCalibrating},
           Case{FsmState::kFailsafeLink, false, custom, mav::kMavStateCritical},
           Case{FsmState::kStartup, false, custom, mav::kMavStateBoot},
       }) {
    Telemetry t(50.0, 0.025);
    t.Restart(0);
    RecordingSink sink;
    TelemetrySnapshot snap;
    snap.state = c.state;
    snap.flags.armed = c.armed;
    t.Tick(0, snap, sink);
    const auto* hb = sink.Last<mav::Heartbeat>();
    ASSERT_NE(hb, nullptr);
    EXPECT_EQ(hb->custom_mode, static_cast<std::uint32_t>(c.state));
    EXPECT_EQ(hb->base_mode, c.base_mode) << ToString(c.state);
    EXPECT_EQ(hb->system_status, c.system_status) << ToString(c.state);
  }
}

TEST(Telemetry, SysStatusHealthFollowsTheFlagsAndThePrearmCheck) {
  Telemetry t(50.0, 0.025);
  RecordingSink sink;
  TelemetrySnapshot snap;
  snap.state = FsmState::kSafe;
  snap.flags = AllGood();
  snap.parser.bad_checksum = 70'000;
  t.Restart(0);
  t.Tick(0, snap, sink);
  const auto* ss = sink.Last<mav::SysStatus>();
  ASSERT_NE(ss, nullptr);
  EXPECT_EQ(ss->sensors_health, ss->sensors_present) << "all healthy, arming would pass";
  EXPECT_EQ(ss->sensors_enabled, ss->sensors_present);
  EXPECT_EQ(ss->errors_comm, 65535) << "saturated";
  snap.flags.magnetometer_calibrated = false;
  t.Restart(0);
  t.Tick(0, snap, sink);
  ss = sink.Last<mav::SysStatus>();
  EXPECT_EQ(ss->sensors_health & mav::kSensor3dMag, 0u);
  EXPECT_EQ(ss->sensors_health & mav::kSensorPrearmCheck, 0u);
  EXPECT_NE(ss->sensors_health & mav::kSensor3dGyro, 0u);
}

TEST(Telemetry, TheSampleMessagesCarryTheSampleAndItsTime) {
  Telemetry t(50.0, 0.05);
  t.Restart(0);
  RecordingSink sink;
  TelemetrySnapshot snap = WithSample();
  snap.sensors.truth_valid = true;
  snap.sensors.truth.x_m = 2.5;
  t.Tick(0, snap, sink);
  const auto* imu = sink.Last<mav::HighresImu>();
  ASSERT_NE(imu, nullptr);
  EXPECT_EQ(imu->time_usec, 123'456u);
  EXPECT_EQ(imu->acc_m_s2[2], 9.81f);
  EXPECT_EQ(imu->gyro_rad_s[2], 0.5f);
  EXPECT_EQ(imu->mag_gauss[0], 0.25f);
  EXPECT_EQ(imu->fields_updated, 0x1FF);
  const auto* wd = sink.Last<mav::WheelDistance>();
  ASSERT_NE(wd, nullptr);
  EXPECT_EQ(wd->count, 2);
  EXPECT_DOUBLE_EQ(wd->distance_m[0], 0.25 * 2 * std::numbers::pi * 0.05);
  EXPECT_DOUBLE_EQ(wd->distance_m[1], -0.125 * 2 * std::numbers::pi * 0.05);
  const auto* mh = sink.Last<mav::UgvMagHeading>();
  ASSERT_NE(mh, nullptr);
  EXPECT_EQ(mh->calibrated, 1);
  EXPECT_EQ(mh->heading_rad, 1.25f);
  EXPECT_EQ(mh->mag_x_ut, 3.0f);
  EXPECT_EQ(mh->mag_y_ut, -4.0f);
  const auto* truth = sink.Last<mav::UgvTruth>();
  ASSERT_NE(truth, nullptr);
  EXPECT_EQ(truth->time_usec, 123'456u);
  EXPECT_EQ(truth->x_m, 2.5f);
  // The PWM written, in offset binary, at the uptime of the tick (low 32 bits).
  const auto* so = sink.Last<mav::ServoOutputRaw>();
  ASSERT_NE(so, nullptr);
  EXPECT_EQ(so->servo_raw[0], 0);
  EXPECT_EQ(so->servo_raw[1], 21234);
  EXPECT_EQ(so->time_usec, static_cast<std::uint32_t>(5'000'000'000u & 0xFFFFFFFFu));
}

TEST(Telemetry, WithoutCountsPerRevolutionTheCountsAreRevolutions) {
  Telemetry t(50.0, 0.05);
  t.Restart(0);
  RecordingSink sink;
  TelemetrySnapshot snap = WithSample();
  snap.sensors.encoders.counts_per_rev = 0;
  snap.sensors.encoders.left_counts = 2;
  t.Tick(0, snap, sink);
  EXPECT_DOUBLE_EQ(sink.Last<mav::WheelDistance>()->distance_m[0], 2 * 2 * std::numbers::pi * 0.05);
}

}  // namespace
}  // namespace ugv::firmware
