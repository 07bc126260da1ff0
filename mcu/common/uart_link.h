#pragma once
// MAVLink over a UART (docs/firmware.md, "Microcontroller build"): the
// firmware's DatagramSocket on a byte stream. Send writes a whole frame;
// Receive hands over the bytes that arrived since the last call (any split:
// the MAVLink stream parser of the Link finds the frames and resynchronises
// after line noise), so no framing beyond MAVLink's own is added.
// The receive interrupt pushes into a single-producer single-consumer ring;
// a full ring drops bytes (counted), which the parser sees as garbage.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <span>

#include "ugv/io/datagram.h"

namespace ugv::mcu {

/// The board's UART: blocking write of bytes; receive is by interrupt (Push).
class UartPort {
 public:
  virtual ~UartPort() = default;
  virtual void WriteBlocking(const std::uint8_t* data, std::size_t len) = 0;
};

class UartDatagramSocket final : public io::DatagramSocket {
 public:
  explicit UartDatagramSocket(UartPort& port) : port_(port) {}
  bool Send(std::span<const std::uint8_t> datagram) override;
  /// Never waits (timeout_ms is ignored): the scheduler polls.
  long Receive(std::span<std::uint8_t> buffer, int timeout_ms) override;
  /// From the receive interrupt.
  void PushFromIsr(std::uint8_t byte);
  std::uint32_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::size_t kRing = 2048;  // 0.2 s of 115200 baud
  UartPort& port_;
  std::array<std::uint8_t, kRing> ring_{};
  std::atomic<std::uint32_t> head_{0}, tail_{0};  // head written by the ISR, tail by the task
  std::atomic<std::uint32_t> dropped_{0};
};

}  // namespace ugv::mcu
