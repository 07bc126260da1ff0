#pragma once
// Input format of fuzz_mavlink_receive, shared with the seed generator
// (make_corpus.cpp):
//
//   byte 0       setup
//                  bits 0-1  link policy: 0 no key (signed frames accepted unverified),
//                            1 key, unsigned accepted, 2 and 3 key, signing required
//                  bit 2     a magnetometer calibration is stored (arming can pass)
//                  bit 3     storage writes fail (a calibration result cannot be saved)
//                  bit 4     PWM writes fail
//                  bit 5     repair: the checksum of every complete frame of a known
//                            message in a datagram is recomputed before it is
//                            received, so mutated fields reach the decoders and the
//                            command handling instead of stopping at the checksum
//                  bit 6     re-sign: frames with the signed flag get a valid signature
//                            with kKey and a fresh timestamp (after the repair)
//   then records, until the input ends:
//     byte len   datagram length (0-255; a short last record takes what is left)
//     byte ctl   bits 0-5  virtual time that passes after the datagram, in 25 ms
//                          steps; the firmware loops run once per 100 ms of it
//                bit 6     the magnetometer is offline during that time
//                bit 7     the IMU is offline during that time
//     len bytes  one UDP datagram from the companion
//
// The key is fixed (kKey), so seeds can carry valid signatures; virtual time
// starts at kUnixStartUs / kMonoStartUs and the signing clock follows it.

#include <array>
#include <cstdint>
#include <vector>

#include "ugv/mavlink/link.h"

namespace ugv::fuzz::receive {

inline constexpr std::uint8_t kPolicyNoKey = 0;
inline constexpr std::uint8_t kPolicyKeyOptional = 1;
inline constexpr std::uint8_t kPolicyKeyRequired = 2;
inline constexpr std::uint8_t kSetupCalibrated = 1u << 2;
inline constexpr std::uint8_t kSetupStorageFails = 1u << 3;
inline constexpr std::uint8_t kSetupPwmFails = 1u << 4;
inline constexpr std::uint8_t kSetupRepair = 1u << 5;
inline constexpr std::uint8_t kSetupResign = 1u << 6;

inline constexpr std::uint8_t kCtlTimeMask = 0x3F;
inline constexpr std::int64_t kTimeStepUs = 25'000;
inline constexpr std::int64_t kLoopPeriodUs =
    100'000;  ///< sensing, actuation, telemetry, supervision
inline constexpr std::uint8_t kCtlMagOffline = 1u << 6;
inline constexpr std::uint8_t kCtlImuOffline = 1u << 7;

inline constexpr std::uint64_t kUnixStartUs = 1'717'200'000'000'000;  // 2024-06-01
inline constexpr std::int64_t kMonoStartUs = 1'000'000;

inline constexpr std::uint8_t kFirmwareSysid = 1;
inline constexpr std::uint8_t kCompanionSysid = 255;
inline constexpr std::uint8_t kCompanionCompid = 190;

inline mavlink::SecretKey Key() {
  mavlink::SecretKey k{};
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = static_cast<std::uint8_t>(0xA0 + i);
  return k;
}

inline bool HasKey(std::uint8_t setup) { return (setup & 3) != kPolicyNoKey; }
inline bool RequiresSigning(std::uint8_t setup) { return (setup & 3) >= kPolicyKeyRequired; }

/// The signing time at virtual monotonic time `mono_us`.
inline std::uint64_t SigningTs(std::int64_t mono_us) {
  return mavlink::SigningTimestampFromUnixUs(kUnixStartUs + static_cast<std::uint64_t>(mono_us));
}

/// The calibration matching the fake magnetometer (hard iron, soft iron, field).
inline constexpr const char* kCalibrationJson =
    R"({"hard_iron_ut":[11.0,-7.0],"soft_iron_correction":[0.911780,-0.070137,-0.070137,1.102152],)"
    R"("field_ut":22.955})";

}  // namespace ugv::fuzz::receive
