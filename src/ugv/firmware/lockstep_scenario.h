#pragma once
// The recorded stream of the lockstep check (lockstep.h): a companion session
// and the sensors of a robot, written as a stream file. The companion signs
// with kLockstepKey and goes through the firmware's cases: an unsigned frame,
// arming refused (uncalibrated), the magnetometer calibration (a turn in place
// seen by the gyro and a hard/soft-iron-distorted field), auto mode with
// actuator commands, a forged frame (wrong key), a replayed frame, a link
// loss and its recovery, a magnetometer fault while armed and its recovery,
// manual mode, a refused mode, a reboot. The sensor values carry seeded
// noise, so the stream depends only on the seed.

#include <cstdint>
#include <vector>

namespace ugv::firmware {

struct LockstepScenarioOptions {
  std::uint64_t seed = 1;
};

/// The stream file's bytes (lockstep.h format).
std::vector<std::uint8_t> MakeLockstepScenario(const LockstepScenarioOptions& options = {});

}  // namespace ugv::firmware
