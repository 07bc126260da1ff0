#pragma once
// Fixed capacities of the firmware core's buffers (all statically sized: nothing
// grows after start-up). The microcontroller build (UGV_BARE_METAL) uses smaller
// ones so that the core fits the K64F's 256 KB of SRAM with room to spare
// (docs/firmware.md, "Footprint and timing").

#include <cstddef>

namespace ugv::firmware {

#if defined(UGV_BARE_METAL)
inline constexpr std::size_t kLogQueueCapacity = 16;  ///< records (~0.3 KB each)
inline constexpr std::size_t kMaxCalSamples = 1200;   ///< 12 s of turning at 100 Hz
inline constexpr std::size_t kOutboxCapacity = 16;    ///< queued ACK/STATUSTEXT messages
inline constexpr std::size_t kJitterBins = 2000;      ///< 10 µs bins: deviations up to 20 ms
#else
inline constexpr std::size_t kLogQueueCapacity = 1024;
inline constexpr std::size_t kMaxCalSamples = 6000;
inline constexpr std::size_t kOutboxCapacity = 64;
inline constexpr std::size_t kJitterBins = 10000;  ///< deviations up to 100 ms
#endif

}  // namespace ugv::firmware
