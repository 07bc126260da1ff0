// The state machine's transition table, the shared state, and the commander's
// arming checks.

#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "ugv/firmware/commander.h"
#include "ugv/firmware/fsm.h"

namespace ugv::firmware {
namespace {

using S = FsmState;
using E = FsmEvent;

TEST(Fsm, StartsThroughInitAndStartupIntoSafe) {
  EXPECT_EQ(NextState(S::kInit, E::kInitDone), S::kStartup);
  EXPECT_EQ(NextState(S::kStartup, E::kStartupDone), S::kSafe);
  EXPECT_FALSE(NextState(S::kInit, E::kSelectAuto));
}

TEST(Fsm, OperativeStatesSelectEachOther) {
  EXPECT_EQ(NextState(S::kSafe, E::kSelectAuto), S::kRunAuto);
  EXPECT_EQ(NextState(S::kRunAuto, E::kSelectManual), S::kRunManual);
  EXPECT_EQ(NextState(S::kRunManual, E::kSelectSafe), S::kSafe);
}

TEST(Fsm, LinkLossOnlyFromRunningStatesAndRecoversToSafe) {
  EXPECT_EQ(NextState(S::kRunAuto, E::kLinkLost), S::kFailsafeLink);
  EXPECT_EQ(NextState(S::kRunManual, E::kLinkLost), S::kFailsafeLink);
  EXPECT_FALSE(NextState(S::kSafe, E::kLinkLost));
  EXPECT_EQ(NextState(S::kFailsafeLink, E::kLinkRestored), S::kSafe);
  EXPECT_FALSE(NextState(S::kFailsafeLink, E::kSelectAuto)) << "failure states need recovery first";
}

TEST(Fsm, SensorFailureFromAnyOperativeStateRecoversToSafe) {
  for (S s : {S::kSafe, S::kRunAuto, S::kRunManual, S::kCalibrating, S::kFailsafeLink}) {
    EXPECT_EQ(NextState(s, E::kSensorFailed), S::kFailsafeSensor) << ToString(s);
  }
  EXPECT_EQ(NextState(S::kFailsafeSensor, E::kSensorsRecovered), S::kSafe);
  EXPECT_FALSE(NextState(S::kFailsafeSensor, E::kSelectManual));
}

TEST(Fsm, CalibrationOnlyFromSafe) {
  EXPECT_EQ(NextState(S::kSafe, E::kCalibrationStart), S::kCalibrating);
  EXPECT_FALSE(NextState(S::kRunAuto, E::kCalibrationStart));
  EXPECT_EQ(NextState(S::kCalibrating, E::kCalibrationDone), S::kSafe);
}

TEST(Fsm, StorageFailureAtStartupIsAFailureStateWithNoWayOutButARestart) {
  EXPECT_EQ(NextState(S::kStartup, E::kStorageFailed), S::kFailsafeStorage);
  EXPECT_TRUE(IsFailure(S::kFailsafeStorage));
  EXPECT_EQ(ToString(S::kFailsafeStorage), "SYS_FAILSAFE_STORAGE");
  for (S s : {S::kInit, S::kSafe, S::kRunAuto, S::kCalibrating, S::kFailsafeSensor}) {
    EXPECT_FALSE(NextState(s, E::kStorageFailed)) << ToString(s);
  }
  for (E e : {E::kInitDone, E::kStartupDone, E::kSelectSafe, E::kSelectAuto, E::kSelectManual,
              E::kCalibrationStart, E::kCalibrationDone, E::kLinkLost, E::kLinkRestored,
              E::kSensorFailed, E::kSensorsRecovered, E::kStorageFailed}) {
    EXPECT_FALSE(NextState(S::kFailsafeStorage, e)) << ToString(e);
  }
}

SystemFlags Healthy() {
  SystemFlags f;
  f.encoders_online = f.imu_online = f.magnetometer_online = f.magnetometer_calibrated = true;
  f.pwm_active = true;
  return f;
}

TEST(StateMachine, AppliesAllowedEventsAndRefusesTheOthers) {
  StateMachine m;
  EXPECT_EQ(m.state(), S::kInit);
  EXPECT_FALSE(m.Transition(E::kSelectAuto));
  EXPECT_EQ(m.state(), S::kInit);
  EXPECT_TRUE(m.Transition(E::kInitDone));
  EXPECT_TRUE(m.Transition(E::kStartupDone));
  EXPECT_TRUE(m.Transition(E::kSelectAuto));
  EXPECT_EQ(m.state(), S::kRunAuto);
  m.Reset();
  EXPECT_EQ(m.state(), S::kInit);
}

TEST(StateMachine, OfTwoTasksLeavingTheSameStateOnlyOneDoes) {
  // A failsafe and a recovery racing: each event is allowed once from its state.
  for (int round = 0; round < 200; ++round) {
    StateMachine m;
    m.Transition(E::kInitDone);
    m.Transition(E::kStartupDone);
    m.Transition(E::kSelectAuto);
    std::atomic<int> won{0};
    std::vector<std::thread> tasks;
    for (int i = 0; i < 4; ++i) {
      tasks.emplace_back([&] { won += m.Transition(E::kLinkLost) ? 1 : 0; });
    }
    for (auto& t : tasks) t.join();
    EXPECT_EQ(won.load(), 1);
    EXPECT_EQ(m.state(), S::kFailsafeLink);
  }
}

TEST(Commander, ArmsWhenAllChecksPass) {
  Commander c;
  c.Update([](SystemFlags& f) { f = Healthy(); });
  EXPECT_TRUE(c.TryArm(S::kSafe).ok);
  EXPECT_TRUE(c.armed());
  c.Disarm();
  EXPECT_FALSE(c.armed());
}

TEST(Commander, RefusalNamesTheFailingCheck) {
  SystemFlags f = Healthy();
  f.magnetometer_calibrated = false;
  EXPECT_EQ(Commander::CheckArming(f, S::kSafe).reason, "magnetometer not calibrated");
  f = Healthy();
  f.imu_online = false;
  EXPECT_EQ(Commander::CheckArming(f, S::kSafe).reason, "IMU offline");
  f = Healthy();
  f.encoders_online = false;
  EXPECT_EQ(Commander::CheckArming(f, S::kRunAuto).reason, "encoders offline");
  EXPECT_FALSE(Commander::CheckArming(Healthy(), S::kFailsafeLink).ok);
  EXPECT_FALSE(Commander::CheckArming(Healthy(), S::kInit).ok);
}

TEST(Commander, FailedStorageRefusesArmingFirst) {
  SystemFlags f = Healthy();
  f.storage_failed = true;
  EXPECT_EQ(Commander::CheckArming(f, S::kSafe).reason, kArmRefusalStorage);
  f.imu_online = false;
  EXPECT_EQ(Commander::CheckArming(f, S::kFailsafeStorage).reason, kArmRefusalStorage);
  // No storage at all (disabled) is not a failure: storage_mounted alone does not matter.
  f = Healthy();
  f.storage_mounted = false;
  EXPECT_TRUE(Commander::CheckArming(f, S::kSafe).ok);
}

TEST(Commander, RefusedArmLeavesDisarmed) {
  Commander c;
  EXPECT_FALSE(c.TryArm(S::kSafe).ok);
  EXPECT_FALSE(c.armed());
}

}  // namespace
}  // namespace ugv::firmware
