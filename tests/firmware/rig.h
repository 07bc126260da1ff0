#pragma once
// Test rig: the firmware in-process on the host HAL, with a MAVLink peer on a
// real loopback UDP socket playing the companion.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <thread>

#include "ugv/firmware/firmware.h"
#include "ugv/firmware/host/twin_hal.h"
#include "ugv/mavlink/link.h"

namespace ugv::firmware::testing {

inline std::string TempDir(const std::string& tag) {
  const auto p =
      std::filesystem::temp_directory_path() / ("ugv_fw_" + tag + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

/// A calibration file matching the twin's default distortion (so arming passes).
inline void WriteCalibration(const std::string& dir) {
  host::DirectoryStorage s(dir);
  std::string why;
  s.Mount(&why);
  s.WriteFileAtomic(
      kCalibrationFile,
      R"({"hard_iron_ut":[11.0,-7.0],"soft_iron_correction":[0.911780,-0.070137,-0.070137,1.102152],)"
      R"("field_ut":22.955})");
}

/// The companion side: a UDP socket and a MAVLink Link (sysid 255).
class Peer {
 public:
  explicit Peer(mavlink::LinkConfig cfg = DefaultConfig()) : link_(cfg) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a));
    socklen_t len = sizeof(a);
    getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
  }
  ~Peer() { ::close(fd_); }
  static mavlink::LinkConfig DefaultConfig() {
    mavlink::LinkConfig c;
    c.sysid = 255;
    c.compid = 190;
    return c;
  }
  int port() const { return port_; }
  void set_target(int port) { target_port_ = port; }
  void SendRaw(std::span<const std::uint8_t> bytes) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(static_cast<std::uint16_t>(target_port_));
    ::sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  }
  std::vector<std::uint8_t> Pack(const mavlink::Message& m) {
    std::array<std::uint8_t, mavlink::kMaxFrameLen> buf{};
    const std::size_t n = link_.Pack(m, Now(), buf);
    return {buf.begin(), buf.begin() + n};
  }
  void Send(const mavlink::Message& m) { SendRaw(Pack(m)); }
  static std::uint64_t Now() {
    return mavlink::SigningTimestampFromUnixUs(
        static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                       std::chrono::system_clock::now().time_since_epoch())
                                       .count()));
  }
  /// Receives until pred(message) returns true or timeout; returns whether it did.
  bool WaitFor(const std::function<bool(const mavlink::Message&)>& pred, double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    std::array<std::uint8_t, 2048> buf{};
    bool found = false;
    while (!found && std::chrono::steady_clock::now() < end) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      const ssize_t n = ::recv(fd_, buf.data(), buf.size(), 0);
      if (n <= 0) continue;
      link_.Receive(std::span<const std::uint8_t>(buf.data(), static_cast<std::size_t>(n)), Now(),
                    [&](const mavlink::FrameView&, const mavlink::Message& m) {
                      if (!found && pred(m)) found = true;
                    });
    }
    return found;
  }
  /// Waits for the COMMAND_ACK of `command`; returns its result or -1.
  int WaitAck(std::uint16_t command, double timeout_s = 2.0) {
    int result = -1;
    WaitFor(
        [&](const mavlink::Message& m) {
          const auto* a = std::get_if<mavlink::CommandAck>(&m);
          if (a && a->command == command) result = a->result;
          return a && a->command == command;
        },
        timeout_s);
    return result;
  }
  mavlink::Link& link() { return link_; }

 private:
  mavlink::Link link_;
  int fd_ = -1;
  int port_ = 0;
  int target_port_ = 0;
};

inline mavlink::CommandLong Command(std::uint16_t cmd, float p1 = 0, float p2 = 0) {
  mavlink::CommandLong c;
  c.command = cmd;
  c.param[0] = p1;
  c.param[1] = p2;
  c.target_system = 1;
  c.target_component = 1;
  return c;
}

/// The firmware running in a thread on the host HAL. The storage is a fresh
/// temporary directory, or `storage_dir` when given (then nothing is written to it).
class Rig {
 public:
  Rig(const std::string& tag, FirmwareOptions fo = {}, bool calibrated = true,
      mavlink::LinkConfig peer_cfg = Peer::DefaultConfig(), const std::string& storage_dir = {})
      : dir_(storage_dir.empty() ? TempDir(tag) : storage_dir), peer_(peer_cfg) {
    if (calibrated && storage_dir.empty()) WriteCalibration(dir_);
    host::HostHalOptions ho;
    ho.storage_dir = dir_;
    ho.udp_local = {"127.0.0.1", 0};
    ho.udp_remote = {"127.0.0.1", peer_.port()};
    ho.shell_port = 0;
    hal_ = std::make_unique<host::HostHal>(ho);
    peer_.set_target(hal_->socket().local_port());
    fw_ = std::make_unique<Firmware>(hal_->hal(), fo);
    thread_ = std::thread([this] { reason_ = fw_->Run(); });
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while ((!fw_->running() || fw_->sensors().seq == 0) && std::chrono::steady_clock::now() < end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  ~Rig() { Stop(); }
  StopReason Stop() {
    if (thread_.joinable()) {
      fw_->RequestStop(StopReason::kExternal);
      thread_.join();
    }
    return reason_;
  }
  Firmware& fw() { return *fw_; }
  Peer& peer() { return peer_; }
  host::HostHal& hal() { return *hal_; }
  const std::string& dir() const { return dir_; }
  /// Sends heartbeats every 100 ms from a background thread while alive.
  void StartHeartbeats() {
    hb_ = std::jthread([this](std::stop_token st) {
      Peer p;  // its own socket, same sysid
      p.set_target(hal_->socket().local_port());
      while (!st.stop_requested()) {
        mavlink::Heartbeat hb;
        hb.type = mavlink::kMavTypeOnboardController;
        hb.autopilot = mavlink::kMavAutopilotInvalid;
        p.Send(hb);
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    });
  }
  void StopHeartbeats() {
    hb_.request_stop();
    if (hb_.joinable()) hb_.join();
  }

 private:
  std::string dir_;
  Peer peer_;
  std::unique_ptr<host::HostHal> hal_;
  std::unique_ptr<Firmware> fw_;
  std::thread thread_;
  StopReason reason_ = StopReason::kNone;
  std::jthread hb_;
};

inline bool WaitUntil(const std::function<bool()>& pred, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return pred();
}

}  // namespace ugv::firmware::testing
