// The sensing task's parts (sensing.h): reading and checking the sensors, and
// the sensors' health the sensor failsafe acts on.

#include "ugv/firmware/sensing.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fakes.h"

namespace ugv::firmware {
namespace {

using testing::FakeEncoders;
using testing::FakeImu;
using testing::FakeMagnetometer;
using testing::FakeTruth;

struct Board {
  FakeEncoders encoders;
  FakeImu imu;
  FakeMagnetometer mag;
  FakeTruth truth;
  Hal hal() {
    Hal h;
    h.encoders = &encoders;
    h.imu = &imu;
    h.magnetometer = &mag;
    return h;
  }
};

TEST(ReadSensors, ReadsEverySensorAndCountsTheSamples) {
  Board b;
  b.encoders.reading.left_counts = 42;
  b.imu.reading.gyro_rad_s[2] = 0.5;
  b.mag.reading.field_ut[0] = 20;
  SensorData s;
  ReadSensors(b.hal(), 1234, s);
  EXPECT_EQ(s.time_us, 1234);
  EXPECT_EQ(s.seq, 1u);
  EXPECT_TRUE(s.encoders_ok && s.imu_ok && s.mag_ok);
  EXPECT_EQ(s.encoders.left_counts, 42);
  EXPECT_EQ(s.imu.gyro_rad_s[2], 0.5);
  EXPECT_EQ(s.mag.field_ut[0], 20);
  EXPECT_FALSE(s.truth_valid) << "no truth source";
  ReadSensors(b.hal(), 11234, s);
  EXPECT_EQ(s.seq, 2u);
}

TEST(ReadSensors, AFailedReadOrANonFiniteValueIsASensorOffline) {
  Board b;
  SensorData s;
  b.encoders.ok = false;
  ReadSensors(b.hal(), 0, s);
  EXPECT_FALSE(s.encoders_ok);
  EXPECT_TRUE(s.imu_ok && s.mag_ok);
  b.encoders.ok = true;
  b.encoders.reading.right_rad_s = NAN;
  b.imu.reading.accel_m_s2[1] = INFINITY;
  b.mag.reading.field_ut[2] = NAN;
  ReadSensors(b.hal(), 0, s);
  EXPECT_FALSE(s.encoders_ok);
  EXPECT_FALSE(s.imu_ok);
  EXPECT_FALSE(s.mag_ok);
}

TEST(ReadSensors, TheTruthIsReadWhenThereIsASource) {
  Board b;
  b.truth.reading.x_m = 1.5;
  Hal h = b.hal();
  h.truth = &b.truth;
  SensorData s;
  ReadSensors(h, 0, s);
  EXPECT_TRUE(s.truth_valid);
  EXPECT_EQ(s.truth.x_m, 1.5);
}

SensorData Online(bool encoders, bool imu, bool mag) {
  SensorData s;
  s.encoders_ok = encoders;
  s.imu_ok = imu;
  s.mag_ok = mag;
  return s;
}

TEST(SensorHealth, TheCommandersFlagsFollowTheSensorsStatus) {
  Commander commander;
  commander.Update(
      [](SystemFlags& f) { f.encoders_online = f.imu_online = f.magnetometer_online = true; });
  SensorHealth health;
  health.StartFrom(commander.flags());
  EXPECT_TRUE(health.Observe(Online(true, true, true), 10, commander));
  EXPECT_FALSE(health.Observe(Online(true, false, true), 20, commander));
  EXPECT_FALSE(commander.flags().imu_online);
  EXPECT_TRUE(commander.flags().encoders_online);
  EXPECT_TRUE(health.Observe(Online(true, true, true), 30, commander));
  EXPECT_TRUE(commander.flags().imu_online);
}

TEST(SensorHealth, OnlyAChangeOfStatusWritesTheFlags) {
  Commander commander;
  SensorHealth health;
  health.StartFrom(commander.flags());  // all offline
  health.Observe(Online(true, true, true), 10, commander);
  EXPECT_TRUE(commander.flags().magnetometer_online);
  // Another writer's change of an online flag stays until the status changes again:
  // the health writes only on a change it saw.
  commander.Update([](SystemFlags& f) { f.magnetometer_online = false; });
  health.Observe(Online(true, true, true), 20, commander);
  EXPECT_FALSE(commander.flags().magnetometer_online);
}

TEST(SensorHealth, TheOnlineTimeStartsAtTheFirstAllOnlineSample) {
  Commander commander;
  SensorHealth health;
  EXPECT_FALSE(health.OnlineLongerThan(5'000'000, 1'000'000)) << "never online";
  health.Observe(Online(true, true, true), 1'000'000, commander);
  health.Observe(Online(true, true, true), 1'500'000, commander);
  EXPECT_FALSE(health.OnlineLongerThan(2'000'000, 1'000'000));
  EXPECT_TRUE(health.OnlineLongerThan(2'000'001, 1'000'000));
  health.Observe(Online(true, true, false), 2'100'000, commander);
  EXPECT_FALSE(health.OnlineLongerThan(9'000'000, 1'000'000)) << "a sensor is offline";
  health.Observe(Online(true, true, true), 2'200'000, commander);
  EXPECT_FALSE(health.OnlineLongerThan(3'200'000, 1'000'000));
  EXPECT_TRUE(health.OnlineLongerThan(3'200'001, 1'000'000));
}

TEST(SensorHealth, TheFailureTextNamesTheFirstOfflineSensor) {
  EXPECT_STREQ(SensorHealth::FailureText(Online(false, false, false)),
               "FAILSAFE: encoders offline, motors stopped, disarmed");
  EXPECT_STREQ(SensorHealth::FailureText(Online(true, false, false)),
               "FAILSAFE: IMU offline, motors stopped, disarmed");
  EXPECT_STREQ(SensorHealth::FailureText(Online(true, true, false)),
               "FAILSAFE: magnetometer offline, motors stopped, disarmed");
}

}  // namespace
}  // namespace ugv::firmware
