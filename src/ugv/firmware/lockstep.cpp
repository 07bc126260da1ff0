#include "ugv/firmware/lockstep.h"

#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <new>

#include "ugv/core/fixed_text.h"
#include "ugv/firmware/firmware.h"
#include "ugv/firmware/ram_storage.h"
#include "ugv/mavlink/link.h"

namespace ugv::firmware {

namespace {

namespace mav = ugv::mavlink;

constexpr std::size_t kSensorsPayload = 5 * 8 + 9 * 8 + 1;
constexpr std::size_t kRecordHeader = 1 + 8;

template <class T>
T Load(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);  // both targets are little-endian (checked below)
  return v;
}
static_assert(std::endian::native == std::endian::little, "the stream format is little-endian");

template <class T>
void Store(std::vector<std::uint8_t>& out, T v) {
  std::uint8_t b[sizeof v];
  std::memcpy(b, &v, sizeof v);
  out.insert(out.end(), b, b + sizeof v);
}

/// One record of the stream, as read by a cursor.
struct Record {
  LockstepRecordKind kind{};
  std::int64_t t_us = 0;
  const std::uint8_t* payload = nullptr;
  std::size_t length = 0;
};

/// Parses the record at `pos`; false (error set) when malformed.
bool ParseRecord(std::span<const std::uint8_t> s, std::size_t pos, Record* r, std::size_t* next,
                 const char** error) {
  if (s.size() - pos < kRecordHeader) return (*error = "record header cut short", false);
  r->kind = static_cast<LockstepRecordKind>(s[pos]);
  r->t_us = Load<std::int64_t>(&s[pos + 1]);
  std::size_t p = pos + kRecordHeader;
  switch (r->kind) {
    case LockstepRecordKind::kDatagram: {
      if (s.size() - p < 2) return (*error = "datagram length cut short", false);
      r->length = Load<std::uint16_t>(&s[p]);
      p += 2;
      if (r->length == 0 || r->length > kMaxLockstepDatagram)
        return (*error = "datagram length 0 or above 512", false);
      break;
    }
    case LockstepRecordKind::kSensors:
      r->length = kSensorsPayload;
      break;
    case LockstepRecordKind::kEnd:
      r->length = 0;
      break;
    default:
      return (*error = "unknown record kind (1 datagram, 2 sensors, 3 end)", false);
  }
  if (s.size() - p < r->length) return (*error = "record payload cut short", false);
  r->payload = &s[p];
  *next = p + r->length;
  return true;
}

LockstepSensors DecodeSensors(const std::uint8_t* p) {
  LockstepSensors s;
  s.encoders.left_counts = Load<std::int64_t>(p);
  s.encoders.right_counts = Load<std::int64_t>(p + 8);
  s.encoders.left_rad_s = Load<double>(p + 16);
  s.encoders.right_rad_s = Load<double>(p + 24);
  s.encoders.counts_per_rev = Load<double>(p + 32);
  p += 40;
  for (int i = 0; i < 3; ++i) s.imu.gyro_rad_s[i] = Load<double>(p + 8 * i);
  for (int i = 0; i < 3; ++i) s.imu.accel_m_s2[i] = Load<double>(p + 24 + 8 * i);
  for (int i = 0; i < 3; ++i) s.mag.field_ut[i] = Load<double>(p + 48 + 8 * i);
  const std::uint8_t online = p[72];
  s.encoders_online = (online & 1) != 0;
  s.imu_online = (online & 2) != 0;
  s.mag_online = (online & 4) != 0;
  return s;
}

/// Everything the replay HAL shares.
class Replay {
 public:
  Replay(std::span<const std::uint8_t> stream, LockstepWrite write, void* ctx)
      : stream_(stream), write_(write), ctx_(ctx) {}

  /// Checks every record; sets the end time.
  bool Validate(LockstepResult* result) {
    if (stream_.size() < sizeof kLockstepMagic ||
        std::memcmp(stream_.data(), kLockstepMagic, sizeof kLockstepMagic) != 0) {
      result->error = "not a lockstep stream (no UGVLOCK1 header)";
      return false;
    }
    std::size_t pos = sizeof kLockstepMagic;
    std::int64_t last_t = INT64_MIN;
    bool have_end = false, have_first = false;
    while (pos < stream_.size()) {
      Record r;
      std::size_t next = 0;
      const char* error = nullptr;
      if (!ParseRecord(stream_, pos, &r, &next, &error)) {
        result->error = error;
        result->error_offset = pos;
        return false;
      }
      if (r.t_us < last_t || r.t_us < 0 || r.t_us > (std::int64_t{1} << 40)) {
        result->error = "record time goes back, is negative or beyond 2^40 us";
        result->error_offset = pos;
        return false;
      }
      if (have_end) {
        result->error = "record after the end record";
        result->error_offset = pos;
        return false;
      }
      if (!have_first) first_us_ = r.t_us;
      have_first = true;
      last_t = r.t_us;
      if (r.kind == LockstepRecordKind::kEnd) {
        have_end = true;
        end_us_ = r.t_us;
      }
      pos = next;
    }
    if (!have_end) {
      result->error = "no end record";
      result->error_offset = pos;
      return false;
    }
    return true;
  }

  std::int64_t first_us() const { return first_us_; }
  std::int64_t end_us() const { return end_us_; }
  std::int64_t now() const { return now_; }
  const LockstepSensors& sensors() const { return sensors_; }

  /// Moves the time; applies the sensor records up to it.
  void SetTime(std::int64_t now) {
    now_ = now;
    Record r;
    std::size_t end = 0;
    while (Next(&sensor_pos_, LockstepRecordKind::kSensors, &r, &end) && r.t_us <= now_) {
      sensors_ = DecodeSensors(r.payload);
      sensor_pos_ = end;
    }
  }
  /// The next datagram due, copied into `out`; 0 when none.
  long TakeDatagram(std::span<std::uint8_t> out) {
    Record r;
    std::size_t end = 0;
    if (!Next(&datagram_pos_, LockstepRecordKind::kDatagram, &r, &end) || r.t_us > now_ ||
        r.length > out.size())
      return 0;
    std::memcpy(out.data(), r.payload, r.length);
    datagram_pos_ = end;
    ++datagrams_taken_;
    return static_cast<long>(r.length);
  }

  /// An output line "ls T_MS ...", part of the comparison.
  template <class... Args>
  void Line(fmt::format_string<Args...> f, Args&&... args) {
    FixedText<192> line;
    line.Format("ls {} ", now_ / 1000).AppendFormat(f, std::forward<Args>(args)...);
    Write(line);
    ++lines_;
  }
  /// A line outside the comparison (no "ls " prefix).
  template <class... Args>
  void Note(fmt::format_string<Args...> f, Args&&... args) {
    FixedText<192> line;
    Write(line.Format(f, std::forward<Args>(args)...));
  }
  std::uint64_t lines() const { return lines_; }
  std::uint64_t datagrams_taken() const { return datagrams_taken_; }

 private:
  void Write(const FixedText<192>& line) {
    char out[194];
    std::memcpy(out, line.view().data(), line.size());
    out[line.size()] = '\n';
    write_(ctx_, out, line.size() + 1);
  }
  /// The record at *pos of `kind`, skipping others (its end in *end); false at the end.
  bool Next(std::size_t* pos, LockstepRecordKind kind, Record* r, std::size_t* end) const {
    if (*pos == 0) *pos = sizeof kLockstepMagic;
    while (*pos < stream_.size()) {
      const char* error = nullptr;
      if (!ParseRecord(stream_, *pos, r, end, &error)) return false;  // validated before
      if (r->kind == kind) return true;
      *pos = *end;
    }
    return false;
  }

  std::span<const std::uint8_t> stream_;
  LockstepWrite write_;
  void* ctx_;
  std::int64_t now_ = 0, first_us_ = 0, end_us_ = 0;
  std::size_t sensor_pos_ = 0, datagram_pos_ = 0;
  LockstepSensors sensors_;
  std::uint64_t lines_ = 0, datagrams_taken_ = 0;
};

class ReplayClock final : public Clock {
 public:
  explicit ReplayClock(const Replay& r) : r_(r) {}
  std::int64_t MonotonicUs() override { return r_.now(); }
  std::uint64_t UnixUs() override {
    return kLockstepUnixOriginUs + static_cast<std::uint64_t>(r_.now());
  }
  void SleepUntilUs(std::int64_t) override {}

 private:
  const Replay& r_;
};

class ReplayPwm final : public PwmOut {
 public:
  explicit ReplayPwm(Replay& r) : r_(r) {}
  bool Write(double left_us, double right_us) override {
    if (!written_ || left_us != left_ || right_us != right_)
      r_.Line("pwm {:.6f} {:.6f}", left_us, right_us);
    written_ = true;
    left_ = left_us;
    right_ = right_us;
    return true;
  }

 private:
  Replay& r_;
  bool written_ = false;
  double left_ = 0, right_ = 0;
};

/// A sensor of the replay HAL: the current record's reading and online flag.
template <class Device, class Reading, Reading LockstepSensors::*kReading,
          bool LockstepSensors::*kOnline>
class ReplaySensor final : public Device {
 public:
  explicit ReplaySensor(const Replay& r) : r_(r) {}
  bool Read(Reading& out) override {
    out = r_.sensors().*kReading;
    return r_.sensors().*kOnline;
  }

 private:
  const Replay& r_;
};
using ReplayEncoders = ReplaySensor<Encoders, EncoderReading, &LockstepSensors::encoders,
                                    &LockstepSensors::encoders_online>;
using ReplayImu =
    ReplaySensor<Imu, ImuReading, &LockstepSensors::imu, &LockstepSensors::imu_online>;
using ReplayMag =
    ReplaySensor<Magnetometer, MagReading, &LockstepSensors::mag, &LockstepSensors::mag_online>;

/// The link: datagrams from the stream in; what the firmware sends is checked
/// and decoded by a companion-side link with the same key.
class ReplaySocket final : public DatagramSocket {
 public:
  ReplaySocket(Replay& r, Clock& clock) : r_(r), clock_(clock), companion_(CompanionConfig()) {}
  long Receive(std::span<std::uint8_t> buffer, int) override { return r_.TakeDatagram(buffer); }
  bool Send(std::span<const std::uint8_t> datagram) override {
    companion_.Receive(datagram, mav::SigningTimestampFromUnixUs(clock_.UnixUs()),
                       [this](const mav::FrameView&, const mav::Message& m) {
                         ++sent_frames_;
                         if (const auto* ack = std::get_if<mav::CommandAck>(&m)) {
                           r_.Line("ack command {} result {}", ack->command, ack->result);
                         } else if (const auto* st = std::get_if<mav::Statustext>(&m)) {
                           r_.Line("text severity {} id {} chunk {} '{}'", st->severity, st->id,
                                   st->chunk_seq, st->view());
                         }
                       });
    return true;
  }
  const mav::LinkStats& companion_stats() const { return companion_.stats(); }
  std::uint64_t sent_frames() const { return sent_frames_; }

 private:
  static mav::LinkConfig CompanionConfig() {
    mav::LinkConfig c;
    c.sysid = 255;
    c.compid = 190;
    c.key = kLockstepKey;
    c.require_signing = true;
    return c;
  }
  Replay& r_;
  Clock& clock_;
  mav::Link companion_;
  std::uint64_t sent_frames_ = 0;
};

class ReplayPlatform final : public Platform {
 public:
  void RegisterThread(std::string_view) override {}
  void UnregisterThread() override {}
  bool RequestRealtime(int) override { return false; }
  std::vector<ThreadStat> Threads() override { return {}; }
  std::string HardwareInfo() override { return "lockstep replay"; }
  std::uint64_t ResidentBytes() override { return 0; }
};

/// Writes a line when the state, the arming or the sensor flags changed.
class Watch {
 public:
  Watch(Replay& r, const Firmware& fw) : r_(r), fw_(fw) {}
  void operator()() {
    const FsmState st = fw_.state();
    if (st != state_) {
      r_.Line("state {} -> {}", ToString(state_), ToString(st));
      state_ = st;
    }
    const SystemFlags f = fw_.flags();
    const int bits = (f.armed ? 1 : 0) | (f.encoders_online ? 2 : 0) | (f.imu_online ? 4 : 0) |
                     (f.magnetometer_online ? 8 : 0) | (f.magnetometer_calibrated ? 16 : 0) |
                     (f.pwm_active ? 32 : 0);
    if (bits != flags_) {
      r_.Line("flags armed {} encoders {} imu {} mag {} calibrated {} pwm {}", bits & 1,
              (bits >> 1) & 1, (bits >> 2) & 1, (bits >> 3) & 1, (bits >> 4) & 1, (bits >> 5) & 1);
      flags_ = bits;
    }
  }

 private:
  Replay& r_;
  const Firmware& fw_;
  FsmState state_ = FsmState::kInit;
  int flags_ = -1;
};

// Every datagram due, one per net_rx step, as the board's task reads one per run;
// `after_step` runs after each.
template <typename AfterStep>
void ReceiveDue(Replay& replay, Firmware& fw, AfterStep after_step) {
  for (int i = 0; i < 64; ++i) {
    const std::uint64_t taken = replay.datagrams_taken();
    const mav::LinkStats before = fw.link_stats();
    fw.ReceiveStep(0);
    after_step();
    if (replay.datagrams_taken() == taken) break;
    const mav::LinkStats after = fw.link_stats();
    if (after.dropped_unsigned != before.dropped_unsigned) replay.Line("rx dropped unsigned");
    if (after.dropped_bad_signature != before.dropped_bad_signature)
      replay.Line("rx dropped bad-signature");
    if (after.dropped_replayed != before.dropped_replayed) replay.Line("rx dropped replayed");
    if (after.dropped_stale != before.dropped_stale) replay.Line("rx dropped stale");
  }
}

void ReportSample(Replay& replay, const Firmware& fw) {
  const SensorData s = fw.sensors();
  const ActuationData a = fw.actuation();
  replay.Line(
      "sample heading {:.12g} mag_cal {:.12g} {:.12g} wheels {:.12g} {:.12g} pwm {:.6f} {:.6f}",
      s.mag_heading_rad, s.mag_cal_x_ut, s.mag_cal_y_ut, s.encoders.left_rad_s,
      s.encoders.right_rad_s, a.pwm_left_us, a.pwm_right_us);
}

void ReportTotals(Replay& replay, const Firmware& fw, const ReplaySocket& socket) {
  const mav::LinkStats ls = fw.link_stats();
  const mav::ParserStats ps = fw.parser_stats();
  replay.Line("link accepted {} unsigned {} bad_signature {} replayed {} stale {} undecodable {}",
              ls.accepted, ls.dropped_unsigned, ls.dropped_bad_signature, ls.dropped_replayed,
              ls.dropped_stale, ls.undecodable);
  replay.Line("parser frames {} bad_checksum {}", ps.frames, ps.bad_checksum);
  const mav::LinkStats cs = socket.companion_stats();
  replay.Line(
      "sent frames {} companion_rejected {}", socket.sent_frames(),
      cs.dropped_unsigned + cs.dropped_bad_signature + cs.dropped_replayed + cs.dropped_stale);
}

}  // namespace

LockstepResult RunLockstep(std::span<const std::uint8_t> stream, LockstepWrite write, void* ctx,
                           const LockstepHooks* hooks) {
  LockstepResult result;
  Replay replay(stream, write, ctx);
  if (!replay.Validate(&result)) return result;

  ReplayClock clock(replay);
  ReplayPwm pwm(replay);
  ReplayEncoders encoders(replay);
  ReplayImu imu(replay);
  ReplayMag mag(replay);
  ReplaySocket socket(replay, clock);
  ReplayPlatform platform;
  RamStorage storage;
  Hal hal;
  hal.clock = &clock;
  hal.pwm = &pwm;
  hal.encoders = &encoders;
  hal.imu = &imu;
  hal.magnetometer = &mag;
  hal.storage = &storage;
  hal.socket = &socket;
  hal.platform = &platform;
  FirmwareOptions options;
  options.storage_enabled = false;
  options.logger_enabled = false;
  options.link.key = kLockstepKey;
  options.link.require_signing = true;

  // Whole milliseconds from the first record; the tasks in the emulated
  // board's priority order (mcu/common/mcu_hal.cpp): sensing, actuation, the
  // link (every datagram due), telemetry, supervision.
  const std::int64_t t0 = replay.first_us() - replay.first_us() % 1000;
  replay.SetTime(t0);
  Firmware fw(hal, options);
  Watch watch(replay, fw);
  fw.Start();
  watch();
  if (hooks && hooks->started) hooks->started(hooks->context);
  const bool count_heap = hooks && hooks->allocations;
  const std::uint64_t heap_at_start = count_heap ? hooks->allocations(hooks->context) : 0;
  std::uint64_t heap_seen = heap_at_start;
  // After each step: the core's allocations in it, if any (the MCU image's hook).
  auto heap = [&](const char* step) {
    if (!count_heap) return;
    const std::uint64_t n = hooks->allocations(hooks->context);
    if (n == heap_seen) return;
    replay.Note("heap {} {} +{}", replay.now() / 1000, step, n - heap_seen);
    heap_seen = n;
  };
  const auto spec = fw.tasks();
  const std::int64_t sense_us = spec[kTaskSensing].period_us,
                     act_us = spec[kTaskActuation].period_us;
  const std::int64_t supervise_us = spec[kTaskSupervise].period_us;
  for (std::int64_t now = t0 + 1000; now <= replay.end_us() && !fw.stop_requested(); now += 1000) {
    replay.SetTime(now);
    const std::int64_t k = now - t0;
    if (k % sense_us == 0) {
      fw.SensingStep(now);
      watch();
      heap("sensing");
    }
    if (k % act_us == 0) {
      fw.ActuationStep(now);
      watch();
      heap("actuation");
    }
    ReceiveDue(replay, fw, [&] {
      watch();
      heap("net_rx");
    });
    if (k % 2000 == 0) {
      fw.SendStep(now);
      watch();
      heap("net_tx");
    }
    if (k % supervise_us == 0) {
      fw.SuperviseStep(now);
      watch();
      heap("supervise");
    }
    if (k % 500000 == 0) ReportSample(replay, fw);
  }
  if (fw.stop_requested()) replay.Line("stop requested (reboot)");
  fw.Finish();
  watch();
  ReportTotals(replay, fw, socket);
  if (count_heap) replay.Note("heap-after-startup {}", heap_seen - heap_at_start);
  replay.Line("end");
  result.ok = true;
  result.lines = replay.lines();
  return result;
}

void AppendLockstepHeader(std::vector<std::uint8_t>& out) {
  out.insert(out.end(), kLockstepMagic, kLockstepMagic + sizeof kLockstepMagic);
}

namespace {
void AppendRecordHeader(std::vector<std::uint8_t>& out, LockstepRecordKind kind,
                        std::int64_t t_us) {
  out.push_back(static_cast<std::uint8_t>(kind));
  Store(out, t_us);
}
}  // namespace

void AppendLockstepDatagram(std::vector<std::uint8_t>& out, std::int64_t t_us,
                            std::span<const std::uint8_t> bytes) {
  AppendRecordHeader(out, LockstepRecordKind::kDatagram, t_us);
  Store(out, static_cast<std::uint16_t>(bytes.size()));
  out.insert(out.end(), bytes.begin(), bytes.end());
}

void AppendLockstepSensors(std::vector<std::uint8_t>& out, std::int64_t t_us,
                           const LockstepSensors& s) {
  AppendRecordHeader(out, LockstepRecordKind::kSensors, t_us);
  Store(out, s.encoders.left_counts);
  Store(out, s.encoders.right_counts);
  Store(out, s.encoders.left_rad_s);
  Store(out, s.encoders.right_rad_s);
  Store(out, s.encoders.counts_per_rev);
  for (double v : s.imu.gyro_rad_s) Store(out, v);
  for (double v : s.imu.accel_m_s2) Store(out, v);
  for (double v : s.mag.field_ut) Store(out, v);
  out.push_back(static_cast<std::uint8_t>((s.encoders_online ? 1 : 0) | (s.imu_online ? 2 : 0) |
                                          (s.mag_online ? 4 : 0)));
}

void AppendLockstepEnd(std::vector<std::uint8_t>& out, std::int64_t t_us) {
  AppendRecordHeader(out, LockstepRecordKind::kEnd, t_us);
}

}  // namespace ugv::firmware
