#include "serial_bridge.h"

#include <arpa/inet.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>

#include "ugv/core/error.h"

namespace ugv::cli {

SerialBridge::SerialBridge(int tcp_port, const io::SocketAddress& udp_local,
                           const io::SocketAddress& udp_remote, double connect_timeout_s)
    : udp_(udp_local, udp_remote) {
  const auto t0 = std::chrono::steady_clock::now();
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(tcp_port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  for (;;) {
    tcp_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (tcp_ < 0) RaiseInputError(fmt::format("serial bridge: socket: errno {}", errno));
    if (::connect(tcp_, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) == 0) break;
    ::close(tcp_);
    tcp_ = -1;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() >
        connect_timeout_s) {
      RaiseInputError(fmt::format("serial bridge: nothing listens on 127.0.0.1:{} after {:.0f} s",
                                  tcp_port, connect_timeout_s));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  const int one = 1;
  ::setsockopt(tcp_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
  thread_ = std::thread([this] { Run(); });
}

SerialBridge::~SerialBridge() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
  if (tcp_ >= 0) ::close(tcp_);
}

void SerialBridge::Run() {
  std::array<std::uint8_t, 4096> buf{};
  while (!stop_.load()) {
    // Datagrams -> stream (non-blocking: the stream side is polled below).
    for (;;) {
      const long n = udp_.Receive(buf, 0);
      if (n <= 0) break;
      std::size_t off = 0;
      while (off < static_cast<std::size_t>(n)) {
        const ssize_t w =
            ::send(tcp_, buf.data() + off, static_cast<std::size_t>(n) - off, MSG_NOSIGNAL);
        if (w <= 0) return;  // the emulator went away
        off += static_cast<std::size_t>(w);
      }
      to_stream_ += static_cast<std::uint64_t>(n);
    }
    pollfd p{tcp_, POLLIN, 0};
    if (::poll(&p, 1, 2) <= 0) continue;
    const ssize_t n = ::recv(tcp_, buf.data(), buf.size(), 0);
    if (n <= 0) return;
    udp_.Send(std::span<const std::uint8_t>(buf.data(), static_cast<std::size_t>(n)));
    from_stream_ += static_cast<std::uint64_t>(n);
  }
}

}  // namespace ugv::cli
