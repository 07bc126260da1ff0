#pragma once
// A bridge between a MAVLink byte stream (the emulated board's UART, exposed by
// QEMU as a TCP server: -serial tcp:HOST:PORT,server) and UDP datagrams (the
// companion's link), both ways, on a thread of its own (docs/sitl.md, "Emulated
// microcontroller"). Bytes are forwarded as they arrive: MAVLink's stream
// parser at either end finds the frames in any split.

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>

#include "ugv/io/udp_socket.h"

namespace ugv::cli {

class SerialBridge {
 public:
  /// Connects to tcp_port on 127.0.0.1 (retrying up to connect_timeout_s);
  /// throws InputError when it cannot. Datagrams arriving at udp_local go to the
  /// stream, stream bytes are sent to udp_remote.
  SerialBridge(int tcp_port, const io::SocketAddress& udp_local,
               const io::SocketAddress& udp_remote, double connect_timeout_s);
  ~SerialBridge();
  SerialBridge(const SerialBridge&) = delete;
  SerialBridge& operator=(const SerialBridge&) = delete;
  std::uint64_t bytes_to_stream() const { return to_stream_.load(); }
  std::uint64_t bytes_from_stream() const { return from_stream_.load(); }

 private:
  void Run();
  int tcp_ = -1;
  io::UdpSocket udp_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> to_stream_{0}, from_stream_{0};
  std::thread thread_;
};

}  // namespace ugv::cli
