#pragma once
// The firmware's end of the MAVLink link (docs/firmware.md, "MAVLink"): the Link
// (sequence, signing, parser and signing policy) on the HAL's datagram socket,
// and a snapshot of its counters for the shell and telemetry. net_rx receives,
// net_tx sends: the Link allows one thread of each (mavlink/link.h).

#include <array>
#include <cstdint>
#include <mutex>
#include <span>
#include <utility>

#include "ugv/firmware/hal.h"
#include "ugv/firmware/sync.h"
#include "ugv/mavlink/link.h"

namespace ugv::firmware {

/// Where a part of the firmware sends its messages: the link (LinkPort), or a
/// test's recorder.
class MessageSink {
 public:
  virtual ~MessageSink() = default;
  virtual void Send(const mavlink::Message& m) = 0;
};

class LinkPort final : public MessageSink {
 public:
  /// Signs with the clock's UNIX time; `clock` and `socket` outlive the port.
  LinkPort(const mavlink::LinkConfig& config, Clock& clock, DatagramSocket& socket)
      : link_(config), clock_(clock), socket_(socket) {}

  /// Packs `m` into a frame (signed when a key is configured) and sends it as one
  /// datagram. The net_tx task's only. Allocates nothing.
  void Send(const mavlink::Message& m) override;

  /// One read of the socket (waits up to timeout_ms; 0 polls): calls
  /// on_message(const FrameView&, const Message&) for each frame of the datagram
  /// that passes the checksum and the signing policy, then updates the counters'
  /// snapshot. The net_rx task's only.
  template <class OnMessage>
  void Receive(int timeout_ms, OnMessage&& on_message) {
    std::array<std::uint8_t, 512> buf{};
    const long n = socket_.Receive(buf, timeout_ms);
    if (n <= 0) return;
    const std::uint64_t now_ts = mavlink::SigningTimestampFromUnixUs(clock_.UnixUs());
    link_.Receive(std::span<const std::uint8_t>(buf.data(), static_cast<std::size_t>(n)), now_ts,
                  std::forward<OnMessage>(on_message));
    std::lock_guard lock(stats_mutex_);
    stats_ = link_.stats();
    parser_stats_ = link_.parser_stats();
  }

  /// The counters after the last datagram (any task).
  mavlink::LinkStats stats() const {
    std::lock_guard lock(stats_mutex_);
    return stats_;
  }
  mavlink::ParserStats parser_stats() const {
    std::lock_guard lock(stats_mutex_);
    return parser_stats_;
  }

 private:
  mavlink::Link link_;
  Clock& clock_;
  DatagramSocket& socket_;
  mutable Mutex stats_mutex_;
  mavlink::LinkStats stats_;           ///< guarded by stats_mutex_
  mavlink::ParserStats parser_stats_;  ///< guarded by stats_mutex_
};

}  // namespace ugv::firmware
