#pragma once
// Lockstep replay of the firmware core (docs/firmware.md, "Lockstep check"): the
// core's tasks stepped one millisecond at a time in virtual time on a replay HAL
// that feeds them a recorded stream (MAVLink datagrams from the companion, sensor
// values, their faults), writing what the core did as text lines: state
// transitions, PWM outputs, the ACKs and STATUSTEXTs it sent, the calibrated
// heading, the link's counters. The same source runs on the host and in the
// Cortex-M4F image (mcu/mps2/lockstep_main.cpp), so the two outputs can be
// compared line by line (tests/mcu/check_lockstep.py). No threads, no clock, no
// exceptions; the output goes through a callback, line by line, without heap.
//
// Stream file (little-endian):
//   "UGVLOCK1"                                    8 bytes, then records:
//   u8 kind, i64 t_us (the firmware's monotonic time, non-decreasing), then
//     kind 1, datagram:  u16 length, the bytes (<= kMaxLockstepDatagram)
//     kind 2, sensors:   i64 left_counts, i64 right_counts, f64 left_rad_s,
//                        f64 right_rad_s, f64 counts_per_rev, f64 gyro[3],
//                        f64 accel[3], f64 mag[3], u8 online (bit 0 encoders,
//                        bit 1 IMU, bit 2 magnetometer)
//     kind 3, end:       nothing (the replay runs until t_us)
// A sensor record holds from its time until the next one; a datagram is read
// by the first net_rx step at or after its time.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "ugv/firmware/hal.h"
#include "ugv/mavlink/signing.h"

namespace ugv::firmware {

inline constexpr char kLockstepMagic[8] = {'U', 'G', 'V', 'L', 'O', 'C', 'K', '1'};
inline constexpr std::size_t kMaxLockstepDatagram = 512;
/// The UNIX time of monotonic time 0 on both sides (for the signing timestamps).
inline constexpr std::uint64_t kLockstepUnixOriginUs = 1704067200ull * 1000000ull;
/// The signing key of the recorded companion and the replayed firmware.
inline constexpr mavlink::SecretKey kLockstepKey = {
    0x6c, 0x6f, 0x63, 0x6b, 0x73, 0x74, 0x65, 0x70, 0x2d, 0x6b, 0x65, 0x79, 0x2d, 0x30, 0x31, 0x32,
    0x33, 0x34, 0x35, 0x36, 0x37, 0x38, 0x39, 0x61, 0x62, 0x63, 0x64, 0x65, 0x66, 0x21, 0x21, 0x21};

enum class LockstepRecordKind : std::uint8_t { kDatagram = 1, kSensors = 2, kEnd = 3 };

struct LockstepSensors {
  EncoderReading encoders;
  ImuReading imu;
  MagReading mag;
  bool encoders_online = true, imu_online = true, mag_online = true;
};

/// Writes one output line (with its newline); ctx is the caller's.
using LockstepWrite = void (*)(void* ctx, const char* text, std::size_t len);

struct LockstepResult {
  bool ok = false;
  std::string_view error;        ///< a static description when !ok (malformed stream)
  std::size_t error_offset = 0;  ///< byte offset of the malformed record
  std::uint64_t lines = 0;
};

/// Optional observers of a replay (the MCU image counts heap allocations).
struct LockstepHooks {
  void* context = nullptr;
  /// After Firmware::Start (start-up ends).
  void (*started)(void* context) = nullptr;
  /// Heap allocations so far; when set, every step that allocated is reported in a
  /// line "heap T_MS STEP +N" and the total after start-up in "heap-after-startup N"
  /// (lines without the "ls " prefix: not part of the comparison).
  std::uint64_t (*allocations)(void* context) = nullptr;
};

/// Replays `stream` through a fresh firmware core (signing required with
/// kLockstepKey, no storage) and writes its output. The replay itself allocates
/// nothing after the core's start-up, so the hooks count the core's allocations.
LockstepResult RunLockstep(std::span<const std::uint8_t> stream, LockstepWrite write, void* ctx,
                           const LockstepHooks* hooks = nullptr);

// --- Writing streams (the host's recorder, tests). ---
void AppendLockstepHeader(std::vector<std::uint8_t>& out);
void AppendLockstepDatagram(std::vector<std::uint8_t>& out, std::int64_t t_us,
                            std::span<const std::uint8_t> bytes);
void AppendLockstepSensors(std::vector<std::uint8_t>& out, std::int64_t t_us,
                           const LockstepSensors& s);
void AppendLockstepEnd(std::vector<std::uint8_t>& out, std::int64_t t_us);

}  // namespace ugv::firmware
