#pragma once
// The outbox (docs/firmware.md, "Threads"): the messages the firmware answers
// with (COMMAND_ACK, STATUSTEXT), queued by any task and sent by net_tx ahead of
// the telemetry. A fixed ring (capacity.h): queuing never allocates, and a full
// ring drops its oldest message, since the newest answer matters most (a flood
// of commands must not block the command handler).

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "ugv/firmware/capacity.h"
#include "ugv/firmware/sync.h"
#include "ugv/mavlink/messages.h"

namespace ugv::firmware {

class Outbox {
 public:
  /// The most STATUSTEXT chunks one text is sent in (a longer one is cut, "...").
  static constexpr std::size_t kMaxStatusChunks = 8;

  /// Queues `m` and wakes the sender.
  void Push(const mavlink::Message& m);
  /// Queues a STATUSTEXT (no allocation); a text longer than 50 characters goes
  /// out in MAVLink 2 chunks (up to kMaxStatusChunks) with a new non-zero id. The
  /// chunks are queued together, so texts of different tasks do not interleave.
  void Status(std::uint8_t severity, std::string_view text);
  /// Takes the oldest message into `out`; false when the outbox is empty.
  bool Pop(mavlink::Message& out);
  /// Wakes the sender without a message (a stop request).
  void Wake() { signal_.Notify(); }
#if !defined(UGV_BARE_METAL)
  /// Waits until a message was queued (or Wake) or timeout_us passed (the host's
  /// net_tx thread; the microcontroller's scheduler polls Pop instead).
  void WaitFor(std::int64_t timeout_us) { signal_.WaitFor(timeout_us); }
#endif

 private:
  void PushLocked(const mavlink::Message& m);

  Mutex mutex_;
  Signal signal_;
  std::array<mavlink::Message, kOutboxCapacity> ring_{};  ///< guarded by mutex_
  std::size_t head_ = 0, count_ = 0;                      ///< guarded by mutex_
  std::atomic<std::uint16_t> status_id_{0};               ///< id of the last chunked STATUSTEXT
};

}  // namespace ugv::firmware
