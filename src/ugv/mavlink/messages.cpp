#include "ugv/mavlink/messages.h"

#include <algorithm>
#include <cstring>

namespace ugv::mavlink {

void Heartbeat::Encode(PayloadWriter& w) const {
  w.Put(custom_mode);
  w.Put(type);
  w.Put(autopilot);
  w.Put(base_mode);
  w.Put(system_status);
  w.Put(mavlink_version);
}
Heartbeat Heartbeat::Decode(PayloadReader& r) {
  Heartbeat m;
  m.custom_mode = r.Get<std::uint32_t>();
  m.type = r.Get<std::uint8_t>();
  m.autopilot = r.Get<std::uint8_t>();
  m.base_mode = r.Get<std::uint8_t>();
  m.system_status = r.Get<std::uint8_t>();
  m.mavlink_version = r.Get<std::uint8_t>();
  return m;
}

void SysStatus::Encode(PayloadWriter& w) const {
  w.Put(sensors_present);
  w.Put(sensors_enabled);
  w.Put(sensors_health);
  w.Put(load_permille);
  w.Put(voltage_battery_mv);
  w.Put(current_battery_ca);
  w.Put(drop_rate_comm);
  w.Put(errors_comm);
  w.PutArray(errors_count);
  w.Put(battery_remaining_pct);
}
SysStatus SysStatus::Decode(PayloadReader& r) {
  SysStatus m;
  m.sensors_present = r.Get<std::uint32_t>();
  m.sensors_enabled = r.Get<std::uint32_t>();
  m.sensors_health = r.Get<std::uint32_t>();
  m.load_permille = r.Get<std::uint16_t>();
  m.voltage_battery_mv = r.Get<std::uint16_t>();
  m.current_battery_ca = r.Get<std::int16_t>();
  m.drop_rate_comm = r.Get<std::uint16_t>();
  m.errors_comm = r.Get<std::uint16_t>();
  r.GetArray(m.errors_count);
  m.battery_remaining_pct = r.Get<std::int8_t>();
  return m;
}

void HighresImu::Encode(PayloadWriter& w) const {
  w.Put(time_usec);
  w.PutArray(acc_m_s2);
  w.PutArray(gyro_rad_s);
  w.PutArray(mag_gauss);
  w.Put(abs_pressure_hpa);
  w.Put(diff_pressure_hpa);
  w.Put(pressure_alt_m);
  w.Put(temperature_degc);
  w.Put(fields_updated);
  w.Put(id);
}
HighresImu HighresImu::Decode(PayloadReader& r) {
  HighresImu m;
  m.time_usec = r.Get<std::uint64_t>();
  r.GetArray(m.acc_m_s2);
  r.GetArray(m.gyro_rad_s);
  r.GetArray(m.mag_gauss);
  m.abs_pressure_hpa = r.Get<float>();
  m.diff_pressure_hpa = r.Get<float>();
  m.pressure_alt_m = r.Get<float>();
  m.temperature_degc = r.Get<float>();
  m.fields_updated = r.Get<std::uint16_t>();
  m.id = r.Get<std::uint8_t>();
  return m;
}

void ServoOutputRaw::Encode(PayloadWriter& w) const {
  w.Put(time_usec);
  for (std::size_t i = 0; i < 8; ++i) w.Put(servo_raw[i]);
  w.Put(port);
  for (std::size_t i = 8; i < 16; ++i) w.Put(servo_raw[i]);
}
ServoOutputRaw ServoOutputRaw::Decode(PayloadReader& r) {
  ServoOutputRaw m;
  m.time_usec = r.Get<std::uint32_t>();
  for (std::size_t i = 0; i < 8; ++i) m.servo_raw[i] = r.Get<std::uint16_t>();
  m.port = r.Get<std::uint8_t>();
  for (std::size_t i = 8; i < 16; ++i) m.servo_raw[i] = r.Get<std::uint16_t>();
  return m;
}

void CommandLong::Encode(PayloadWriter& w) const {
  w.PutArray(param);
  w.Put(command);
  w.Put(target_system);
  w.Put(target_component);
  w.Put(confirmation);
}
CommandLong CommandLong::Decode(PayloadReader& r) {
  CommandLong m;
  r.GetArray(m.param);
  m.command = r.Get<std::uint16_t>();
  m.target_system = r.Get<std::uint8_t>();
  m.target_component = r.Get<std::uint8_t>();
  m.confirmation = r.Get<std::uint8_t>();
  return m;
}

void CommandAck::Encode(PayloadWriter& w) const {
  w.Put(command);
  w.Put(result);
  w.Put(progress);
  w.Put(result_param2);
  w.Put(target_system);
  w.Put(target_component);
}
CommandAck CommandAck::Decode(PayloadReader& r) {
  CommandAck m;
  m.command = r.Get<std::uint16_t>();
  m.result = r.Get<std::uint8_t>();
  m.progress = r.Get<std::uint8_t>();
  m.result_param2 = r.Get<std::int32_t>();
  m.target_system = r.Get<std::uint8_t>();
  m.target_component = r.Get<std::uint8_t>();
  return m;
}

void ManualControl::Encode(PayloadWriter& w) const {
  w.Put(x);
  w.Put(y);
  w.Put(z);
  w.Put(r);
  w.Put(buttons);
  w.Put(target);
  w.Put(buttons2);
  w.Put(enabled_extensions);
  w.Put(s);
  w.Put(t);
}
ManualControl ManualControl::Decode(PayloadReader& rd) {
  ManualControl m;
  m.x = rd.Get<std::int16_t>();
  m.y = rd.Get<std::int16_t>();
  m.z = rd.Get<std::int16_t>();
  m.r = rd.Get<std::int16_t>();
  m.buttons = rd.Get<std::uint16_t>();
  m.target = rd.Get<std::uint8_t>();
  m.buttons2 = rd.Get<std::uint16_t>();
  m.enabled_extensions = rd.Get<std::uint8_t>();
  m.s = rd.Get<std::int16_t>();
  m.t = rd.Get<std::int16_t>();
  return m;
}

Statustext Statustext::Make(std::uint8_t sev, std::string_view s) {
  Statustext m;
  m.severity = sev;
  const std::size_t n = std::min(s.size(), m.text.size());
  std::memcpy(m.text.data(), s.data(), n);
  return m;
}
std::string_view Statustext::view() const {
  const void* nul = std::memchr(text.data(), 0, text.size());
  const std::size_t n = nul ? static_cast<std::size_t>(static_cast<const char*>(nul) - text.data())
                            : text.size();
  return {text.data(), n};
}
bool Statustext::has_terminator() const { return std::memchr(text.data(), 0, text.size()) != nullptr; }

std::size_t SplitStatustext(std::uint8_t severity, std::string_view text, std::uint16_t id,
                            std::span<Statustext> out) {
  constexpr std::size_t kChunk = kStatustextChunkChars;
  if (out.empty()) return 0;
  if (text.size() <= kChunk || out.size() == 1 || id == 0) {
    out[0] = Statustext::Make(severity, text);
    if (text.size() > kChunk) std::memcpy(out[0].text.data() + kChunk - 3, "...", 3);
    return 1;
  }
  // chunk_seq is a uint8_t: at most 256 chunks.
  const std::size_t max_chunks = std::min<std::size_t>(out.size(), 256);
  // n characters take n / 50 + 1 chunks: the last one always has room for the NUL.
  const std::size_t max_chars = max_chunks * kChunk - 1;
  const bool cut = text.size() > max_chars;
  const std::size_t n = cut ? max_chars : text.size();
  const std::size_t chunks = n / kChunk + 1;
  for (std::size_t c = 0; c < chunks; ++c) {
    Statustext& m = out[c];
    m = Statustext{};
    m.severity = severity;
    m.id = id;
    m.chunk_seq = static_cast<std::uint8_t>(c);
    const std::size_t begin = c * kChunk;
    const std::size_t len = std::min(kChunk, n - begin);
    std::memcpy(m.text.data(), text.data() + begin, len);
  }
  if (cut) {
    // The last chunk holds 49 characters and the NUL: its last three become "...".
    Statustext& last = out[chunks - 1];
    std::memcpy(last.text.data() + kChunk - 4, "...", 3);
  }
  return chunks;
}

std::vector<StatustextAssembler::Text> StatustextAssembler::Add(std::uint8_t sysid, std::uint8_t compid,
                                                                const Statustext& m) {
  std::vector<Text> done;
  if (m.id == 0) {
    done.push_back({m.severity, std::string(m.view())});
    return done;
  }
  auto it = std::find_if(pending_.begin(), pending_.end(), [&](const Pending& p) {
    return p.sysid == sysid && p.compid == compid && p.id == m.id;
  });
  if (it != pending_.end() && m.chunk_seq < it->next_seq) {
    // A chunk already taken again: a duplicate, unless a different chunk 0 starts
    // a new text under the same id (then the old one lost its end).
    if (m.chunk_seq != 0 || std::string_view(it->text).substr(0, m.view().size()) == m.view()) return done;
    done.push_back({it->severity, it->text + "..."});
    pending_.erase(it);
    it = pending_.end();
  }
  if (it == pending_.end()) {
    if (pending_.size() >= kMaxPending) {
      auto oldest = std::min_element(pending_.begin(), pending_.end(),
                                     [](const Pending& a, const Pending& b) { return a.started < b.started; });
      done.push_back({oldest->severity, oldest->text + "..."});
      pending_.erase(oldest);
    }
    Pending p;
    p.sysid = sysid;
    p.compid = compid;
    p.id = m.id;
    p.severity = m.severity;
    p.started = arrivals_++;
    pending_.push_back(std::move(p));
    it = pending_.end() - 1;
  }
  if (m.chunk_seq > it->next_seq) it->text += "...";  // chunks lost in between
  it->text += m.view();
  it->next_seq = static_cast<unsigned>(m.chunk_seq) + 1;
  if (m.has_terminator() || it->next_seq > 255) {
    done.push_back({it->severity, std::move(it->text)});
    pending_.erase(it);
  }
  return done;
}

void Statustext::Encode(PayloadWriter& w) const {
  w.Put(severity);
  w.PutArray(text);
  w.Put(id);
  w.Put(chunk_seq);
}
Statustext Statustext::Decode(PayloadReader& r) {
  Statustext m;
  m.severity = r.Get<std::uint8_t>();
  r.GetArray(m.text);
  m.id = r.Get<std::uint16_t>();
  m.chunk_seq = r.Get<std::uint8_t>();
  return m;
}

void WheelDistance::Encode(PayloadWriter& w) const {
  w.Put(time_usec);
  w.PutArray(distance_m);
  w.Put(count);
}
WheelDistance WheelDistance::Decode(PayloadReader& r) {
  WheelDistance m;
  m.time_usec = r.Get<std::uint64_t>();
  r.GetArray(m.distance_m);
  m.count = r.Get<std::uint8_t>();
  return m;
}

void SetActuatorControlTarget::Encode(PayloadWriter& w) const {
  w.Put(time_usec);
  w.PutArray(controls);
  w.Put(group_mlx);
  w.Put(target_system);
  w.Put(target_component);
}
SetActuatorControlTarget SetActuatorControlTarget::Decode(PayloadReader& r) {
  SetActuatorControlTarget m;
  m.time_usec = r.Get<std::uint64_t>();
  r.GetArray(m.controls);
  m.group_mlx = r.Get<std::uint8_t>();
  m.target_system = r.Get<std::uint8_t>();
  m.target_component = r.Get<std::uint8_t>();
  return m;
}

void UgvMagHeading::Encode(PayloadWriter& w) const {
  w.Put(time_usec);
  w.Put(heading_rad);
  w.Put(mag_x_ut);
  w.Put(mag_y_ut);
  w.Put(calibrated);
}
UgvMagHeading UgvMagHeading::Decode(PayloadReader& r) {
  UgvMagHeading m;
  m.time_usec = r.Get<std::uint64_t>();
  m.heading_rad = r.Get<float>();
  m.mag_x_ut = r.Get<float>();
  m.mag_y_ut = r.Get<float>();
  m.calibrated = r.Get<std::uint8_t>();
  return m;
}

void UgvTruth::Encode(PayloadWriter& w) const {
  w.Put(time_usec);
  w.Put(x_m);
  w.Put(y_m);
  w.Put(psi_rad);
  w.Put(v_m_s);
  w.Put(omega_rad_s);
  w.Put(omega_left_rad_s);
  w.Put(omega_right_rad_s);
}
UgvTruth UgvTruth::Decode(PayloadReader& r) {
  UgvTruth m;
  m.time_usec = r.Get<std::uint64_t>();
  m.x_m = r.Get<float>();
  m.y_m = r.Get<float>();
  m.psi_rad = r.Get<float>();
  m.v_m_s = r.Get<float>();
  m.omega_rad_s = r.Get<float>();
  m.omega_left_rad_s = r.Get<float>();
  m.omega_right_rad_s = r.Get<float>();
  return m;
}

namespace {

template <class T>
struct Tag {
  using type = T;
};

/// Calls f(Tag<T>) for the message type with id `msgid`; false when unknown.
template <class F>
bool VisitId(std::uint32_t msgid, F&& f) {
  bool found = false;
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    ((std::variant_alternative_t<I, Message>::kId == msgid
          ? (f(Tag<std::variant_alternative_t<I, Message>>{}), found = true)
          : false),
     ...);
  }(std::make_index_sequence<std::variant_size_v<Message>>{});
  return found;
}

}  // namespace

bool KnownCrcExtra(std::uint32_t msgid, std::uint8_t* crc_extra) {
  // A switch keeps the parser's per-frame lookup cheap.
  switch (msgid) {
    case Heartbeat::kId: *crc_extra = Heartbeat::kCrcExtra; return true;
    case SysStatus::kId: *crc_extra = SysStatus::kCrcExtra; return true;
    case HighresImu::kId: *crc_extra = HighresImu::kCrcExtra; return true;
    case ServoOutputRaw::kId: *crc_extra = ServoOutputRaw::kCrcExtra; return true;
    case CommandLong::kId: *crc_extra = CommandLong::kCrcExtra; return true;
    case CommandAck::kId: *crc_extra = CommandAck::kCrcExtra; return true;
    case ManualControl::kId: *crc_extra = ManualControl::kCrcExtra; return true;
    case Statustext::kId: *crc_extra = Statustext::kCrcExtra; return true;
    case WheelDistance::kId: *crc_extra = WheelDistance::kCrcExtra; return true;
    case SetActuatorControlTarget::kId: *crc_extra = SetActuatorControlTarget::kCrcExtra; return true;
    case UgvMagHeading::kId: *crc_extra = UgvMagHeading::kCrcExtra; return true;
    case UgvTruth::kId: *crc_extra = UgvTruth::kCrcExtra; return true;
    default: return false;
  }
}

std::string_view MessageName(std::uint32_t msgid) {
  switch (msgid) {
    case Heartbeat::kId: return "HEARTBEAT";
    case SysStatus::kId: return "SYS_STATUS";
    case HighresImu::kId: return "HIGHRES_IMU";
    case ServoOutputRaw::kId: return "SERVO_OUTPUT_RAW";
    case CommandLong::kId: return "COMMAND_LONG";
    case CommandAck::kId: return "COMMAND_ACK";
    case ManualControl::kId: return "MANUAL_CONTROL";
    case Statustext::kId: return "STATUSTEXT";
    case WheelDistance::kId: return "WHEEL_DISTANCE";
    case SetActuatorControlTarget::kId: return "SET_ACTUATOR_CONTROL_TARGET";
    case UgvMagHeading::kId: return "UGV_MAG_HEADING";
    case UgvTruth::kId: return "UGV_TRUTH";
    default: return "UNKNOWN";
  }
}

std::optional<Message> DecodeMessage(const FrameView& frame) {
  std::optional<Message> out;
  PayloadReader r(frame.payload, frame.payload_len);
  VisitId(frame.msgid, [&](auto tag) { out.emplace(decltype(tag)::type::Decode(r)); });
  return out;
}

EncodedPayload EncodePayload(const Message& m, std::span<std::uint8_t, kMaxPayloadLen> buf) {
  return std::visit(
      [&](const auto& msg) {
        using T = std::decay_t<decltype(msg)>;
        PayloadWriter w(buf);
        msg.Encode(w);
        return EncodedPayload{T::kId, T::kCrcExtra, w.size()};
      },
      m);
}

}  // namespace ugv::mavlink
