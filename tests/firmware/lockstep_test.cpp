// The lockstep replay (lockstep.h) on the host: the recorded stream drives the
// core through every case it is meant to (so the comparison with the emulated
// board, tests/mcu/check_lockstep.py, compares something), deterministically,
// and malformed streams are refused with the offset of the bad record.

#include "ugv/firmware/lockstep.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <regex>
#include <string>
#include <vector>

#include "ugv/firmware/lockstep_scenario.h"

namespace ugv::firmware {
namespace {

void Collect(void* ctx, const char* text, std::size_t len) {
  static_cast<std::string*>(ctx)->append(text, len);
}

std::string Replay(const std::vector<std::uint8_t>& stream, LockstepResult* result = nullptr) {
  std::string out;
  const LockstepResult r = RunLockstep(stream, &Collect, &out);
  if (result) *result = r;
  return out;
}

bool Has(const std::string& out, const std::string& pattern) {
  return std::regex_search(out, std::regex(pattern));
}

TEST(Lockstep, TheRecordedStreamGoesThroughEveryCase) {
  const std::vector<std::uint8_t> stream = MakeLockstepScenario();
  LockstepResult r;
  const std::string out = Replay(stream, &r);
  ASSERT_TRUE(r.ok) << r.error;
  SCOPED_TRACE(out);
  EXPECT_TRUE(
      Has(out, "\nls 150[0-9] ack command 400 result 2\n"));  // arming refused: not calibrated
  EXPECT_TRUE(
      Has(out, "text severity \\d+ id \\d+ chunk 0 'arming refused: magnetometer not calibrated'"));
  EXPECT_TRUE(Has(out, "ls 2000 state SYS_SAFE -> SYS_CALIBRATING"));
  EXPECT_TRUE(Has(out, "ls 5[0-9]{3} state SYS_CALIBRATING -> SYS_SAFE"));
  EXPECT_TRUE(Has(out, "'calibration done: hard iron"));
  EXPECT_TRUE(Has(out, "ls 6500 state SYS_SAFE -> SYS_RUN_AUTO"));
  EXPECT_TRUE(Has(out, "ls 6600 flags armed 1"));
  // The first actuator command (6.7 s): round(20000 (0.3 + 0.1 sin 6.7)) on both sides' formula.
  const double l = std::round(20000.0 * static_cast<float>(0.30 + 0.10 * std::sin(6.7)));
  const double rr = std::round(20000.0 * static_cast<float>(0.30 + 0.10 * std::cos(1.3 * 6.7)));
  EXPECT_TRUE(Has(out, fmt::format("ls 67[0-9]{{2}} pwm {:.6f} {:.6f}\n", l, rr)))
      << l << " " << rr;
  EXPECT_TRUE(Has(out, "ls 8000 rx dropped bad-signature"));
  EXPECT_TRUE(Has(out, "ls 8500 rx dropped replayed"));
  EXPECT_TRUE(Has(out, "ls 9000 rx dropped unsigned"));
  EXPECT_TRUE(Has(out, "ls 930[0-9] ack command 176 result 2"));
  EXPECT_TRUE(Has(out, "ls 104[0-9]{2} state SYS_RUN_AUTO -> SYS_FAILSAFE_LINK"));
  EXPECT_TRUE(Has(out, "ls 104[0-9]{2} pwm 0.000000 0.000000"));
  EXPECT_TRUE(Has(out, "ls 113[0-9]{2} state SYS_FAILSAFE_LINK -> SYS_SAFE"));
  EXPECT_TRUE(Has(out, "ls 125[0-9]{2} state SYS_RUN_AUTO -> SYS_FAILSAFE_SENSOR"));
  EXPECT_TRUE(Has(out, "FAILSAFE: magnetometer offline"));
  EXPECT_TRUE(Has(out, "ls 13[89][0-9]{2} state SYS_FAILSAFE_SENSOR -> SYS_SAFE"));
  EXPECT_TRUE(Has(out, "ls 14500 state SYS_SAFE -> SYS_RUN_MANUAL"));
  EXPECT_TRUE(Has(out, "ls 172[0-9]{2} state SYS_SAFE -> SYS_FAILSAFE_SENSOR"));
  EXPECT_TRUE(Has(out, "FAILSAFE: IMU offline"));
  EXPECT_TRUE(Has(out, "ls 1880[0-9] ack command 246 result 0"));
  EXPECT_TRUE(Has(out, "stop requested \\(reboot\\)"));
  // Every frame the firmware sent verifies at the companion; the link counted each drop once.
  EXPECT_TRUE(Has(out, "unsigned 2 bad_signature 1 replayed 1 stale 0"));
  EXPECT_TRUE(Has(out, "companion_rejected 0\n"));
  EXPECT_TRUE(Has(out, "\nls \\d+ end\n$"));
  // The magnetometer heading after calibration follows the simulated robot (a number, not NaN).
  EXPECT_TRUE(Has(out, "ls 7000 sample heading -?[0-9]"));
}

TEST(Lockstep, AReplayIsDeterministicAndTheStreamDependsOnlyOnTheSeed) {
  const std::vector<std::uint8_t> a = MakeLockstepScenario(), b = MakeLockstepScenario();
  EXPECT_EQ(a, b);
  LockstepScenarioOptions other;
  other.seed = 2;
  EXPECT_NE(a, MakeLockstepScenario(other));
  EXPECT_EQ(Replay(a), Replay(b));
}

TEST(Lockstep, MalformedStreamsAreRefusedWithTheOffsetOfTheBadRecord) {
  std::vector<std::uint8_t> good;
  AppendLockstepHeader(good);
  AppendLockstepSensors(good, 1000000, LockstepSensors{});
  const std::size_t second = good.size();
  AppendLockstepSensors(good, 1010000, LockstepSensors{});
  AppendLockstepEnd(good, 1100000);
  LockstepResult r;
  Replay(good, &r);
  EXPECT_TRUE(r.ok) << r.error;

  std::vector<std::uint8_t> bad_magic = good;
  bad_magic[0] = 'X';
  Replay(bad_magic, &r);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("UGVLOCK1"), std::string_view::npos);

  std::vector<std::uint8_t> cut(good.begin(), good.end() - 5);
  Replay(cut, &r);
  EXPECT_FALSE(r.ok);

  std::vector<std::uint8_t> kind = good;
  kind[second] = 9;
  std::string out = Replay(kind, &r);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error_offset, second);
  EXPECT_NE(r.error.find("unknown record kind"), std::string_view::npos);
  EXPECT_TRUE(out.empty());  // refused before the core ran

  std::vector<std::uint8_t> back;
  AppendLockstepHeader(back);
  AppendLockstepSensors(back, 2000000, LockstepSensors{});
  const std::size_t backwards = back.size();
  AppendLockstepSensors(back, 1000000, LockstepSensors{});
  AppendLockstepEnd(back, 3000000);
  Replay(back, &r);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error_offset, backwards);

  std::vector<std::uint8_t> no_end;
  AppendLockstepHeader(no_end);
  AppendLockstepSensors(no_end, 1000000, LockstepSensors{});
  Replay(no_end, &r);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("no end record"), std::string_view::npos);

  std::vector<std::uint8_t> huge;
  AppendLockstepHeader(huge);
  const std::vector<std::uint8_t> big(600, 0xFD);
  AppendLockstepDatagram(huge, 1000000, big);
  AppendLockstepEnd(huge, 2000000);
  Replay(huge, &r);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("above 512"), std::string_view::npos);
}

}  // namespace
}  // namespace ugv::firmware
