// Fuzz target: the firmware's whole receive path. Datagrams from the input go
// through the firmware's own net_rx step (Link::Receive: stream parser,
// checksum, signing policy, decoders) into its message and command handling
// (commander, FSM, calibration, reboot), and virtual time between datagrams
// runs the sensing, actuation (link-loss failsafe), supervision and telemetry
// steps, all single-threaded on a fake HAL, so a run is deterministic.
// Input format: receive_input.h. With its repair / re-sign setup bits the
// checksums and signatures of mutated frames are made valid again, so the
// mutations reach the message fields and the command handling.
//
// The firmware's tasks are step functions (firmware.h); this file calls them one
// period at a time. It is compiled with -fno-access-control for the firmware's
// private state (the commander, the outbox, the link, the stop reason).
// Firmware::Run() itself is not used (it starts threads): Start() does its
// SYS_INIT and SYS_STARTUP steps without them.
//
// Oracles (each a finding when violated):
//   - the motors are driven only when armed in SYS_RUN_AUTO / SYS_RUN_MANUAL or
//     while calibrating, never beyond max_pwm_us, never with a non-finite value;
//   - every frame the firmware sends is accepted by a companion link with the
//     same key and policy;
//   - ASan / UBSan, and libFuzzer's timeout and memory limits.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <new>
#include <optional>
#include <span>
#include <string>

#include "receive_input.h"
#include "ugv/firmware/firmware.h"
#include "ugv/mavlink/crc.h"
#include "ugv/mavlink/link.h"

namespace {

namespace fw = ugv::firmware;
namespace mav = ugv::mavlink;
namespace rx = ugv::fuzz::receive;

[[noreturn]] void Finding(const char* what) {
  std::fprintf(stderr, "fuzz_mavlink_receive: %s\n", what);
  __builtin_trap();
}

/// Everything the fake HAL shares: virtual time, faults, the firmware stepped.
struct World {
  std::int64_t mono_us = rx::kMonoStartUs;
  bool mag_offline = false, imu_offline = false, pwm_fails = false, storage_fails = false;
  double heading_rad = 0.0;  ///< of the fake robot, from the PWM last written
  double pwm_left_us = 0.0, pwm_right_us = 0.0;
  std::int64_t left_counts = 0, right_counts = 0;
  fw::Firmware* firmware = nullptr;
  std::unique_ptr<mav::Link> companion;  ///< checks what the firmware sends
  std::uint64_t sent = 0;
  std::span<const std::uint8_t> pending;  ///< the next datagram for net_rx
  bool in_actuation_step = false;
  std::array<double, 2> pwm_last{}, pwm_held{};
  void ApplyPwm(bool held = false) {
    pwm_left_us = held ? pwm_held[0] : pwm_last[0];
    pwm_right_us = held ? pwm_held[1] : pwm_last[1];
  }
};

class FakeClock final : public fw::Clock {
 public:
  explicit FakeClock(World& w) : w_(w) {}
  std::int64_t MonotonicUs() override { return w_.mono_us; }
  std::uint64_t UnixUs() override {
    return rx::kUnixStartUs + static_cast<std::uint64_t>(w_.mono_us);
  }
  // Every firmware loop sleeps once per iteration: end the loop after it.
  void SleepUntilUs(std::int64_t) override {}

 private:
  World& w_;
};

class FakePwm final : public fw::PwmOut {
 public:
  FakePwm(World& w, double max_pwm_us) : w_(w), max_(max_pwm_us) {}
  bool Write(double left_us, double right_us) override {
    if (!std::isfinite(left_us) || !std::isfinite(right_us)) Finding("non-finite PWM written");
    if (std::abs(left_us) > max_ || std::abs(right_us) > max_) Finding("PWM beyond max_pwm_us");
    if (left_us != 0.0 || right_us != 0.0) {
      const fw::Firmware& f = *w_.firmware;
      const fw::FsmState st = f.state();
      const bool may_drive =
          (f.commander_.armed() && fw::IsRunning(st)) || st == fw::FsmState::kCalibrating;
      if (!may_drive) Finding("motors driven while disarmed or outside a running state");
    }
    if (!w_.pwm_fails) {
      // The actuation step's last write is its thread's exit stop (the loop
      // ends after one pass here): the robot keeps the write before it.
      w_.pwm_held = {w_.pwm_last[0], w_.pwm_last[1]};
      w_.pwm_last = {left_us, right_us};
      if (!w_.in_actuation_step) w_.ApplyPwm();
    }
    return !w_.pwm_fails;
  }

 private:
  World& w_;
  double max_;
};

class FakeEncoders final : public fw::Encoders {
 public:
  explicit FakeEncoders(World& w) : w_(w) {}
  bool Read(fw::EncoderReading& out) override {
    w_.left_counts += static_cast<std::int64_t>(w_.pwm_left_us / 100.0);
    w_.right_counts += static_cast<std::int64_t>(w_.pwm_right_us / 100.0);
    out.left_counts = w_.left_counts;
    out.right_counts = w_.right_counts;
    out.left_rad_s = w_.pwm_left_us / 2000.0;
    out.right_rad_s = w_.pwm_right_us / 2000.0;
    out.counts_per_rev = 1000.0;
    return true;
  }

 private:
  World& w_;
};

// A turn in place at the calibration PWM (14000 us) is 3 rad/s: at the
// 100 ms sensing period a calibration collects 24 samples over 7 rad.
class FakeImu final : public fw::Imu {
 public:
  explicit FakeImu(World& w) : w_(w) {}
  bool Read(fw::ImuReading& out) override {
    const double rate = 3.0 * (w_.pwm_right_us - w_.pwm_left_us) / (2.0 * 14000.0);
    w_.heading_rad += rate * static_cast<double>(rx::kLoopPeriodUs) * 1e-6;
    out.gyro_rad_s[0] = out.gyro_rad_s[1] = 0.0;
    out.gyro_rad_s[2] = rate;
    out.accel_m_s2[0] = out.accel_m_s2[1] = 0.0;
    out.accel_m_s2[2] = 9.81;
    return !w_.imu_offline;
  }

 private:
  World& w_;
};

// Hard iron (11, -7) uT and a mild soft iron on a 22.955 uT horizontal field.
class FakeMagnetometer final : public fw::Magnetometer {
 public:
  explicit FakeMagnetometer(World& w) : w_(w) {}
  bool Read(fw::MagReading& out) override {
    const double bx = 22.955 * std::cos(w_.heading_rad), by = -22.955 * std::sin(w_.heading_rad);
    out.field_ut[0] = 11.0 + 1.10 * bx + 0.07 * by;
    out.field_ut[1] = -7.0 + 0.07 * bx + 0.91 * by;
    out.field_ut[2] = -40.0;
    return !w_.mag_offline;
  }

 private:
  World& w_;
};

class MemoryStorage final : public fw::Storage {
 public:
  explicit MemoryStorage(World& w) : w_(w) {}
  bool Mount(std::string*) override { return true; }
  std::vector<fw::FileInfo> List() override {
    std::vector<fw::FileInfo> out;
    for (const auto& [name, content] : files_) out.push_back({name, content.size()});
    return out;
  }
  using fw::Storage::ReadFile;
  bool ReadFile(std::string_view name, std::string* content, std::string* reason) override {
    const auto it = files_.find(std::string(name));
    if (it == files_.end()) {
      if (reason != nullptr) *reason = "no such file in the storage";
      return false;
    }
    *content = it->second;
    return true;
  }
  bool WriteFileAtomic(std::string_view name, std::string_view content) override {
    if (w_.storage_fails) return false;
    files_[std::string(name)] = std::string(content);
    return true;
  }
  bool Remove(std::string_view name) override { return files_.erase(std::string(name)) > 0; }
  int CreateNew(std::string_view) override { return w_.storage_fails ? -1 : 0; }
  bool Append(int, std::span<const char>) override { return !w_.storage_fails; }
  void Close(int) override {}

 private:
  World& w_;
  std::map<std::string, std::string> files_;
};

// UGV_FUZZ_TRACE=1: print what the firmware answers (to check what a seed reaches).
bool Trace() {
  static const bool on = std::getenv("UGV_FUZZ_TRACE") != nullptr;
  return on;
}
void PrintSent(const mav::Message& m) {
  if (const auto* a = std::get_if<mav::CommandAck>(&m)) {
    std::fprintf(stderr, "  ack  command %u result %u\n", a->command, a->result);
  } else if (const auto* t = std::get_if<mav::Statustext>(&m)) {
    std::fprintf(stderr, "  text %.*s\n", static_cast<int>(t->view().size()), t->view().data());
  } else if (const auto* h = std::get_if<mav::Heartbeat>(&m)) {
    std::fprintf(stderr, "  hb   state %s%s\n",
                 std::string(fw::ToString(static_cast<fw::FsmState>(h->custom_mode))).c_str(),
                 (h->base_mode & mav::kModeFlagSafetyArmed) ? " armed" : "");
  }
}

class FakeSocket final : public fw::DatagramSocket {
 public:
  explicit FakeSocket(World& w) : w_(w) {}
  // What the firmware sends must be accepted by the companion's link.
  bool Send(std::span<const std::uint8_t> datagram) override {
    const std::uint64_t before = w_.companion->stats().accepted;
    w_.companion->Receive(datagram, rx::SigningTs(w_.mono_us),
                          [](const mav::FrameView&, const mav::Message& m) {
                            if (Trace()) PrintSent(m);
                          });
    ++w_.sent;
    if (w_.companion->stats().accepted != before + 1)
      Finding("a frame the firmware sent was not accepted");
    return true;
  }
  // net_rx: hands over the pending datagram.
  long Receive(std::span<std::uint8_t> buffer, int) override {
    const std::size_t n = std::min(buffer.size(), w_.pending.size());
    std::copy_n(w_.pending.begin(), n, buffer.begin());
    w_.pending = {};
    return static_cast<long>(n);
  }

 private:
  World& w_;
};

class FakePlatform final : public fw::Platform {
 public:
  void RegisterThread(std::string_view) override {}
  void UnregisterThread() override {}
  bool RequestRealtime(int) override { return false; }
  std::vector<fw::ThreadStat> Threads() override { return {}; }
  std::string HardwareInfo() override { return "fuzz"; }
  std::uint64_t ResidentBytes() override { return 0; }
};

fw::FirmwareOptions Options(std::uint8_t setup) {
  fw::FirmwareOptions o;
  o.sensing_rate_hz = o.actuation_rate_hz = o.telemetry_rate_hz = 1e6 / rx::kLoopPeriodUs;
  o.calibration_timeout_s = 5.0;
  o.logger_enabled = false;
  o.link.sysid = rx::kFirmwareSysid;
  o.link.compid = mav::kCompIdAutopilot1;
  if (rx::HasKey(setup)) o.link.key = rx::Key();
  o.link.require_signing = rx::RequiresSigning(setup);
  return o;
}

inline constexpr std::int64_t kBootUs = 2'000'000;

/// The firmware object (about 150 kB) in static storage: a fresh heap block
/// per input costs more page faults than the input's processing.
class FirmwareSlot {
 public:
  FirmwareSlot() = default;
  FirmwareSlot(const FirmwareSlot&) = delete;
  FirmwareSlot& operator=(const FirmwareSlot&) = delete;
  ~FirmwareSlot() { Reset(); }
  fw::Firmware& Emplace(const fw::Hal& hal, const fw::FirmwareOptions& options) {
    Reset();
    f_ = new (storage_) fw::Firmware(hal, options);
    return *f_;
  }
  void Reset() {
    if (f_ != nullptr) f_->~Firmware();
    f_ = nullptr;
  }

 private:
  alignas(fw::Firmware) static inline unsigned char storage_[sizeof(fw::Firmware)];
  fw::Firmware* f_ = nullptr;
};

/// Setup bits 5 and 6 (receive_input.h): rewrites in place the checksum of
/// every complete frame of a known message in `d`, and with `signer` the
/// signature block of the signed ones.
void RepairFrames(std::span<std::uint8_t> d, bool repair, mav::FrameSigner* signer,
                  std::uint64_t now_ts) {
  std::size_t i = 0;
  while (i + mav::kHeaderLen + mav::kChecksumLen <= d.size()) {
    if (d[i] != mav::kMagicV2) {
      ++i;
      continue;
    }
    const std::size_t len = d[i + 1];
    const bool is_signed = (d[i + 2] & mav::kIncompatSigned) != 0;
    const std::size_t total =
        mav::kHeaderLen + len + mav::kChecksumLen + (is_signed ? mav::kSignatureLen : 0);
    const std::uint32_t id =
        d[i + 7] | (d[i + 8] << 8) | (static_cast<std::uint32_t>(d[i + 9]) << 16);
    std::uint8_t extra = 0;
    if (i + total > d.size() || !mav::KnownCrcExtra(id, &extra)) {
      ++i;
      continue;
    }
    if (repair) {
      std::uint16_t crc = mav::CrcAccumulate(&d[i + 1], mav::kHeaderLen - 1 + len, mav::kCrcInit);
      crc = mav::CrcAccumulate(extra, crc);
      d[i + mav::kHeaderLen + len] = static_cast<std::uint8_t>(crc & 0xFF);
      d[i + mav::kHeaderLen + len + 1] = static_cast<std::uint8_t>(crc >> 8);
    }
    if (is_signed && signer != nullptr) signer->Sign(d.subspan(i, total), now_ts);
    i += total;
  }
}

/// The net_tx task's outbox drain (ACKs and texts, without the telemetry tick).
void DrainOutbox(fw::Firmware& f) {
  for (mav::Message m; f.outbox_.Pop(m);) f.link_.Send(m);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t setup = data[0];
  World w;
  w.storage_fails = (setup & rx::kSetupStorageFails) != 0;
  w.pwm_fails = (setup & rx::kSetupPwmFails) != 0;
  mav::LinkConfig companion;
  companion.sysid = rx::kCompanionSysid;
  companion.compid = rx::kCompanionCompid;
  if (rx::HasKey(setup)) companion.key = rx::Key();
  companion.require_signing = rx::RequiresSigning(setup);
  w.companion = std::make_unique<mav::Link>(companion);

  const fw::FirmwareOptions options = Options(setup);
  FakeClock clock(w);
  FakePwm pwm(w, options.max_pwm_us);
  FakeEncoders encoders(w);
  FakeImu imu(w);
  FakeMagnetometer magnetometer(w);
  MemoryStorage storage(w);
  FakeSocket socket(w);
  FakePlatform platform;
  fw::Hal hal;
  hal.clock = &clock;
  hal.pwm = &pwm;
  hal.encoders = &encoders;
  hal.imu = &imu;
  hal.magnetometer = &magnetometer;
  hal.storage = &storage;
  hal.socket = &socket;
  hal.platform = &platform;
  if (setup & rx::kSetupCalibrated) {
    const bool fails = w.storage_fails;
    w.storage_fails = false;
    storage.WriteFileAtomic(fw::kCalibrationFile, rx::kCalibrationJson);
    w.storage_fails = fails;
  }

  FirmwareSlot slot;
  fw::Firmware* firmware = &slot.Emplace(hal, options);
  w.firmware = firmware;
  firmware->Start();
  DrainOutbox(*firmware);

  const bool repair = (setup & rx::kSetupRepair) != 0;
  std::optional<mav::FrameSigner> signer;
  if (setup & rx::kSetupResign) signer.emplace(rx::Key(), 0);
  std::array<std::uint8_t, 255> datagram{};

  std::int64_t next_tick_us = w.mono_us + rx::kLoopPeriodUs;
  int reboots = 0;
  std::size_t pos = 1;
  while (pos + 2 <= size) {
    const std::size_t len = std::min<std::size_t>(data[pos], size - pos - 2);
    const std::uint8_t ctl = data[pos + 1];
    std::copy_n(data + pos + 2, len, datagram.begin());
    pos += 2 + len;
    RepairFrames(std::span(datagram.data(), len), repair, signer ? &*signer : nullptr,
                 rx::SigningTs(w.mono_us));
    w.pending = std::span(datagram.data(), len);

    firmware->ReceiveStep(0);
    DrainOutbox(*firmware);

    w.mag_offline = (ctl & rx::kCtlMagOffline) != 0;
    w.imu_offline = (ctl & rx::kCtlImuOffline) != 0;
    for (int s = 0; s < (ctl & rx::kCtlTimeMask); ++s) {
      w.mono_us += rx::kTimeStepUs;
      if (w.mono_us < next_tick_us) continue;
      next_tick_us += rx::kLoopPeriodUs;
      firmware->SensingStep(w.mono_us);
      w.in_actuation_step = true;
      firmware->ActuationStep(w.mono_us);
      w.in_actuation_step = false;
      w.ApplyPwm(/*held=*/true);
      firmware->SuperviseStep(w.mono_us);
      DrainOutbox(*firmware);
      firmware->SendStep(w.mono_us);  // the telemetry tick (the outbox is empty)
      if (firmware->stop_reason_.load() == fw::StopReason::kReset) {
        // Rebooted (MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN): a fresh firmware, as on the board.
        // Booting takes time: the new signer's clock starts past the old one's last timestamp.
        if (++reboots > 2) return 0;
        slot.Reset();
        w.mono_us += kBootUs;
        next_tick_us = w.mono_us + rx::kLoopPeriodUs;
        firmware = &slot.Emplace(hal, options);
        w.firmware = firmware;
        firmware->Start();
        DrainOutbox(*firmware);
      }
    }
  }
  return 0;
}
