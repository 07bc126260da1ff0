// The MAVLink command handling (command_handler.h) against a fake firmware:
// which message becomes which command or request, and which ACK and STATUSTEXT
// answer it.

#include "ugv/firmware/command_handler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "fakes.h"

namespace ugv::firmware {
namespace {

namespace mav = ugv::mavlink;

class FakeTarget final : public CommandTarget {
 public:
  ArmResult Arm() override {
    ++arms;
    return arm_result;
  }
  void Disarm() override { ++disarms; }
  bool armed() const override { return is_armed; }
  bool Request(FsmEvent e, Reason* reason) override {
    requests.push_back(e);
    if (!allow) *reason = "not now";
    return allow;
  }
  bool StartCalibration(Reason* reason) override {
    ++calibrations;
    if (!allow) *reason = "disarm first";
    return allow;
  }
  ArmResult arm_result{true, "armed"};
  bool is_armed = false, allow = true;
  int arms = 0, disarms = 0, calibrations = 0;
  std::vector<FsmEvent> requests;
};

class CommandHandlerTest : public ::testing::Test {
 protected:
  CommandHandlerTest() { handler.Restart(start_us); }
  void Handle(const mav::Message& m, std::uint8_t sysid = 255) {
    mav::FrameView f;
    f.sysid = sysid;
    f.compid = 190;
    handler.Handle(f, m);
  }
  static mav::CommandLong Command(std::uint16_t cmd, float p1 = 0, float p2 = 0,
                                  std::uint8_t target = 1) {
    mav::CommandLong c;
    c.command = cmd;
    c.param[0] = p1;
    c.param[1] = p2;
    c.target_system = target;
    return c;
  }
  static mav::SetActuatorControlTarget Actuators(float left, float right,
                                                 std::uint64_t time_usec = 0) {
    mav::SetActuatorControlTarget a;
    a.controls[0] = left;
    a.controls[1] = right;
    a.time_usec = time_usec;
    a.target_system = 1;
    return a;
  }
  std::vector<mav::Message> Sent() {
    std::vector<mav::Message> out;
    for (mav::Message m; outbox.Pop(m);) out.push_back(m);
    return out;
  }
  /// The one ACK sent, and the text of the one STATUSTEXT (empty when none).
  std::pair<mav::CommandAck, std::string> Answer() {
    const auto sent = Sent();
    mav::CommandAck ack;
    std::string text;
    int acks = 0;
    for (const auto& m : sent) {
      if (const auto* a = std::get_if<mav::CommandAck>(&m)) {
        ack = *a;
        ++acks;
      } else if (const auto* st = std::get_if<mav::Statustext>(&m)) {
        text += st->view();
      }
    }
    EXPECT_EQ(acks, 1);
    return {ack, text};
  }

  const std::int64_t start_us = 1'000'000;
  testing::FakeClock clock;
  GlobalData data;
  Outbox outbox;
  FakeTarget target;
  CommandHandler handler{clock, data, outbox, target, 1, 15000.0};
};

TEST_F(CommandHandlerTest, AHeartbeatKeepsTheLinkAlive) {
  clock.now_us = 5'000'000;
  Handle(mav::Heartbeat{});
  EXPECT_EQ(data.commands().last_link_us, 5'000'000);
  EXPECT_TRUE(Sent().empty());
}

TEST_F(CommandHandlerTest, OurOwnEchoAndMessagesForAnotherSystemAreIgnored) {
  Handle(mav::Heartbeat{}, /*sysid=*/1);
  Handle(Command(mav::kCmdComponentArmDisarm, 1, 0, /*target=*/7));
  mav::ManualControl mc;
  mc.target = 9;
  mc.x = 1000;
  Handle(mc);
  EXPECT_EQ(data.commands().last_link_us, 0);
  EXPECT_EQ(data.commands().manual_forward, 0.0);
  EXPECT_EQ(target.arms, 0);
  EXPECT_TRUE(Sent().empty());
  Handle(Command(mav::kCmdComponentArmDisarm, 1, 0, /*target=*/0));  // 0: every system
  EXPECT_EQ(target.arms, 1);
}

TEST_F(CommandHandlerTest, ArmingIsAcknowledgedToTheSenderAndAnnounced) {
  clock.now_us = 2'000'000;
  Handle(Command(mav::kCmdComponentArmDisarm, 1));
  const auto [ack, text] = Answer();
  EXPECT_EQ(ack.command, mav::kCmdComponentArmDisarm);
  EXPECT_EQ(ack.result, mav::kResultAccepted);
  EXPECT_EQ(ack.target_system, 255);
  EXPECT_EQ(ack.target_component, 190);
  EXPECT_EQ(text, "armed");
  EXPECT_EQ(data.commands().last_link_us, 2'000'000) << "a command is link activity";
}

TEST_F(CommandHandlerTest, ARefusedArmIsDeniedWithTheReason) {
  target.arm_result = {false, "magnetometer not calibrated"};
  Handle(Command(mav::kCmdComponentArmDisarm, 1));
  const auto [ack, text] = Answer();
  EXPECT_EQ(ack.result, mav::kResultDenied);
  EXPECT_EQ(text, "arming refused: magnetometer not calibrated");
}

TEST_F(CommandHandlerTest, DisarmingIsAcknowledgedQuietly) {
  Handle(Command(mav::kCmdComponentArmDisarm, 0));
  EXPECT_EQ(target.disarms, 1);
  const auto [ack, text] = Answer();
  EXPECT_EQ(ack.result, mav::kResultAccepted);
  EXPECT_EQ(text, "");
}

TEST_F(CommandHandlerTest, SetModeSelectsByCustomModeOrByTheBaseModeFlags) {
  const float custom = mav::kModeFlagCustomModeEnabled;
  const std::vector<std::pair<mav::CommandLong, FsmEvent>> cases = {
      {Command(mav::kCmdDoSetMode, custom, 3), FsmEvent::kSelectAuto},
      {Command(mav::kCmdDoSetMode, custom, 4), FsmEvent::kSelectManual},
      {Command(mav::kCmdDoSetMode, custom, 2), FsmEvent::kSelectSafe},
      {Command(mav::kCmdDoSetMode, mav::kModeFlagAutoEnabled, 0), FsmEvent::kSelectAuto},
      {Command(mav::kCmdDoSetMode, mav::kModeFlagManualInputEnabled, 0), FsmEvent::kSelectManual},
      {Command(mav::kCmdDoSetMode, 0, 0), FsmEvent::kSelectSafe},
  };
  for (const auto& [command, event] : cases) {
    target.requests.clear();
    Handle(command);
    ASSERT_EQ(target.requests.size(), 1u);
    EXPECT_EQ(target.requests[0], event) << command.param[0] << " " << command.param[1];
    EXPECT_EQ(Answer().first.result, mav::kResultAccepted);
  }
}

TEST_F(CommandHandlerTest, SetModeRefusalsSayWhy) {
  Handle(Command(mav::kCmdDoSetMode, mav::kModeFlagCustomModeEnabled, 7));
  auto [ack, text] = Answer();
  EXPECT_EQ(ack.result, mav::kResultDenied);
  EXPECT_EQ(text, "mode 7 is not selectable (2 safe, 3 auto, 4 manual)");
  Handle(Command(mav::kCmdDoSetMode, 1, 3.5f));
  std::tie(ack, text) = Answer();
  EXPECT_EQ(text, "mode change refused: base mode 1 / custom mode 3.5 are not whole numbers >= 0");
  Handle(Command(mav::kCmdDoSetMode, NAN, 3));
  EXPECT_EQ(Answer().first.result, mav::kResultDenied);
  EXPECT_TRUE(target.requests.empty()) << "nothing requested for a bad mode";
  target.allow = false;
  Handle(Command(mav::kCmdDoSetMode, mav::kModeFlagCustomModeEnabled, 3));
  std::tie(ack, text) = Answer();
  EXPECT_EQ(ack.result, mav::kResultDenied);
  EXPECT_EQ(text, "mode change refused: not now");
}

TEST_F(CommandHandlerTest, OnlyTheMagnetometerCanBeCalibrated) {
  Handle(Command(mav::kCmdPreflightCalibration, 0, 0));
  EXPECT_EQ(Answer().first.result, mav::kResultUnsupported);
  EXPECT_EQ(target.calibrations, 0);
  Handle(Command(mav::kCmdPreflightCalibration, 0, 1));
  EXPECT_EQ(Answer().first.result, mav::kResultAccepted);
  EXPECT_EQ(target.calibrations, 1);
  target.allow = false;
  Handle(Command(mav::kCmdPreflightCalibration, 0, 1));
  const auto [ack, text] = Answer();
  EXPECT_EQ(ack.result, mav::kResultDenied);
  EXPECT_EQ(text, "calibration refused: disarm first");
}

TEST_F(CommandHandlerTest, ARebootIsDueOnceAfterItsAckHadTimeToGoOut) {
  clock.now_us = 3'000'000;
  Handle(Command(mav::kCmdPreflightRebootShutdown, 2));  // 2: shutdown, not supported
  EXPECT_EQ(Answer().first.result, mav::kResultUnsupported);
  target.is_armed = true;
  Handle(Command(mav::kCmdPreflightRebootShutdown, 1));
  auto [ack, text] = Answer();
  EXPECT_EQ(ack.result, mav::kResultDenied);
  EXPECT_EQ(text, "reboot refused: disarm first");
  EXPECT_FALSE(handler.RebootDue(9'000'000));
  target.is_armed = false;
  Handle(Command(mav::kCmdPreflightRebootShutdown, 1));
  std::tie(ack, text) = Answer();
  EXPECT_EQ(ack.result, mav::kResultAccepted);
  EXPECT_EQ(text, "rebooting");
  EXPECT_FALSE(handler.RebootDue(3'199'999));
  EXPECT_TRUE(handler.RebootDue(3'200'000));
  EXPECT_FALSE(handler.RebootDue(3'300'000)) << "once";
}

TEST_F(CommandHandlerTest, AnyOtherCommandIsUnsupported) {
  Handle(Command(511));
  const auto [ack, text] = Answer();
  EXPECT_EQ(ack.command, 511);
  EXPECT_EQ(ack.result, mav::kResultUnsupported);
  EXPECT_EQ(text, "");
}

TEST_F(CommandHandlerTest, ManualControlIsTheStickScaledAndClamped) {
  clock.now_us = 4'000'000;
  mav::ManualControl mc;
  mc.target = 1;
  mc.x = 500;
  mc.r = -2000;
  Handle(mc);
  const CommandData c = data.commands();
  EXPECT_EQ(c.manual_forward, 0.5);
  EXPECT_EQ(c.manual_yaw, -1.0);
  EXPECT_EQ(c.manual_time_us, 4'000'000);
  EXPECT_EQ(c.last_link_us, 4'000'000);
}

TEST_F(CommandHandlerTest, AnActuatorCommandStampedNowOrFarAppliesAtOnceRoundedAndClamped) {
  clock.now_us = 3'000'000;  // uptime 2 s
  const std::uint64_t uptime = 2'000'000;
  for (std::uint64_t stamp :
       {std::uint64_t{0}, uptime - 1, uptime, uptime + kMaxScheduleAheadUs + 1,
        std::uint64_t{1'700'000'000'000'000}}) {
    data.UpdateCommands([](CommandData& c) { c = CommandData{}; });
    Handle(Actuators(0.123456f, -2.0f, stamp));
    const CommandData c = data.commands();
    EXPECT_EQ(c.auto_pwm_left_us, std::round(static_cast<double>(0.123456f) * 20000.0)) << stamp;
    EXPECT_EQ(c.auto_pwm_right_us, -15000.0) << "clamped to max_pwm_us";
    EXPECT_EQ(c.auto_time_us, 3'000'000);
    EXPECT_EQ(c.pending_at_us, 0);
    EXPECT_EQ(c.last_link_us, 3'000'000);
  }
}

TEST_F(CommandHandlerTest, AnActuatorCommandStampedAheadIsHeldForItsTime) {
  clock.now_us = 3'000'000;  // uptime 2 s
  Handle(Actuators(0.25f, 0.25f));
  Handle(Actuators(0.5f, -0.5f, 2'200'000));
  CommandData c = data.commands();
  EXPECT_EQ(c.auto_pwm_left_us, 5000) << "the held command does not apply yet";
  EXPECT_EQ(c.pending_pwm_left_us, 10000);
  EXPECT_EQ(c.pending_pwm_right_us, -10000);
  EXPECT_EQ(c.pending_at_us, start_us + 2'200'000);
  // The furthest stamp held: kMaxScheduleAheadUs ahead (a newer one replaces the held one).
  Handle(Actuators(0.5f, -0.5f, 2'000'000 + kMaxScheduleAheadUs));
  EXPECT_EQ(data.commands().pending_at_us, start_us + 2'000'000 + kMaxScheduleAheadUs);
  Handle(Actuators(0.5f, -0.5f, 2'200'000));
  // A newer one once the held one is due: the held one is applied, not lost.
  clock.now_us = 3'250'000;
  Handle(Actuators(0.1f, 0.1f, 2'400'000));
  c = data.commands();
  EXPECT_EQ(c.auto_pwm_left_us, 10000);
  EXPECT_EQ(c.auto_time_us, 3'250'000);
  EXPECT_EQ(c.pending_at_us, start_us + 2'400'000);
  // An immediate one cancels the held one.
  Handle(Actuators(0.0f, 0.0f));
  EXPECT_EQ(data.commands().pending_at_us, 0);
}

TEST_F(CommandHandlerTest, ANonFiniteOrOtherGroupActuatorCommandIsNoCommandAtAll) {
  Handle(Actuators(NAN, 0.1f));
  auto other = Actuators(0.1f, 0.1f);
  other.group_mlx = 1;
  Handle(other);
  const CommandData c = data.commands();
  EXPECT_EQ(c.auto_pwm_left_us, 0.0);
  EXPECT_EQ(c.last_link_us, 0) << "not link activity either";
}

}  // namespace
}  // namespace ugv::firmware
