#include "uart_link.h"

namespace ugv::mcu {

bool UartDatagramSocket::Send(std::span<const std::uint8_t> datagram) {
  port_.WriteBlocking(datagram.data(), datagram.size());
  return true;
}

long UartDatagramSocket::Receive(std::span<std::uint8_t> buffer, int) {
  const std::uint32_t head = head_.load(std::memory_order_acquire);
  std::uint32_t tail = tail_.load(std::memory_order_relaxed);
  std::size_t n = 0;
  while (tail != head && n < buffer.size()) {
    buffer[n++] = ring_[tail % kRing];
    ++tail;
  }
  tail_.store(tail, std::memory_order_release);
  return static_cast<long>(n);
}

void UartDatagramSocket::PushFromIsr(std::uint8_t byte) {
  const std::uint32_t head = head_.load(std::memory_order_relaxed);
  if (head - tail_.load(std::memory_order_acquire) >= kRing) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  ring_[head % kRing] = byte;
  head_.store(head + 1, std::memory_order_release);
}

}  // namespace ugv::mcu
