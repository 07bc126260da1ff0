// Seed generator for the fuzz targets: writes OUT/<target name>/<seed> from the
// project's own writers, so the seeds follow the formats as they change:
//   mavlink_receive  a frame of every message (Link::Pack), unsigned and signed,
//                    COMMAND_LONG with each supported command, and scenarios
//                    (arming and driving, link loss, calibration, reboot,
//                    sensor fault, bad / replayed / stale signatures, split and
//                    concatenated frames); format: receive_input.h
//   mavlink_parser   streams of every message, unsigned and signed
//   mission          MissionToYaml of the built-in missions (one with every
//                    controller's settings) and config/missions/*.yaml
//   manifest         WriteManifest + WriteCsv (format: fuzz_manifest.cpp)
//   model_file       SaveModel of an ARX and of a NARX of every nonlinearity, and
//                    arrays nested deeper than the reader accepts
//   mat              matio: v4, v5, v5 compressed, v7.3 (when matio has HDF5),
//                    one variable of every class the reader checks
//   csv              WriteCsv, header variants and excerpts of data/
// (bag: its seeds are committed in fuzz/corpus/bag/, written by tests/rosbag with
// ROS's bag library, which this generator does not link; see fuzz_bag.cpp.)
// Output is deterministic. Usage: fuzz_make_corpus OUT_DIR
// (scripts/run-fuzz.sh runs it; to refresh the committed seeds:
//  build-fuzz/bin/fuzz_make_corpus fuzz/corpus).

#include <fmt/format.h>
#include <matio.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "receive_input.h"
#include "ugv/control/controller.h"
#include "ugv/core/csv.h"
#include "ugv/core/error.h"
#include "ugv/core/json.h"
#include "ugv/core/rng.h"
#include "ugv/mavlink/link.h"
#include "ugv/sim/mission.h"
#include "ugv/sysid/data/manifest.h"
#include "ugv/sysid/model_file.h"
#include "ugv/sysid/narx/fit.h"

namespace {

namespace fs = std::filesystem;
namespace mav = ugv::mavlink;
namespace rx = ugv::fuzz::receive;
using Bytes = std::vector<std::uint8_t>;

fs::path g_out;
int g_files = 0;

void Put(const std::string& target, const std::string& name, const void* data, std::size_t size) {
  const fs::path dir = g_out / target;
  fs::create_directories(dir);
  std::ofstream f(dir / name, std::ios::binary | std::ios::trunc);
  f.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!f.flush()) throw std::runtime_error("cannot write " + (dir / name).string());
  ++g_files;
}
void Put(const std::string& target, const std::string& name, const Bytes& b) {
  Put(target, name, b.data(), b.size());
}
void Put(const std::string& target, const std::string& name, const std::string& s) {
  Put(target, name, s.data(), s.size());
}

std::string ReadFile(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read " + p.string());
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// The first `lines` lines of a text file.
std::string Head(const fs::path& p, int lines) {
  std::istringstream in(ReadFile(p));
  std::string out, line;
  for (int i = 0; i < lines && std::getline(in, line); ++i) out += line + "\n";
  return out;
}

fs::path Scratch() {
  static const fs::path p = [] {
    fs::path d = fs::temp_directory_path() / "ugv-fuzz-make-corpus";
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
  }();
  return p;
}

std::string Lower(std::string_view s) {
  std::string out(s);
  for (auto& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// --- MAVLink. ---

mav::LinkConfig CompanionConfig(bool sign, std::uint8_t key_offset = 0) {
  mav::LinkConfig c;
  c.sysid = rx::kCompanionSysid;
  c.compid = rx::kCompanionCompid;
  if (sign) {
    mav::SecretKey k = rx::Key();
    k[0] = static_cast<std::uint8_t>(k[0] + key_offset);
    c.key = k;
  }
  return c;
}

/// One seed of fuzz_mavlink_receive: a setup byte, then records.
class Scenario {
 public:
  Scenario(std::uint8_t setup, bool sign) : link_(CompanionConfig(sign)) {
    bytes_.push_back(setup);
  }

  /// The frame of `m` packed by the companion at the current virtual time.
  Bytes Frame(const mav::Message& m, std::int64_t ts_offset = 0) {
    return FrameOf(link_, m, ts_offset);
  }
  Bytes FrameOf(mav::Link& link, const mav::Message& m, std::int64_t ts_offset = 0) {
    std::array<std::uint8_t, mav::kMaxFrameLen> buf{};
    const std::uint64_t ts =
        static_cast<std::uint64_t>(static_cast<std::int64_t>(rx::SigningTs(mono_)) + ts_offset);
    const std::size_t n = link.Pack(m, ts, buf);
    return {buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n)};
  }
  /// A datagram, then `steps` x 25 ms of virtual time with the `faults` bits.
  Scenario& Datagram(const Bytes& d, int steps = 0, std::uint8_t faults = 0) {
    if (d.size() > 255) throw std::runtime_error("datagram longer than a record holds");
    const int first = std::min(steps, static_cast<int>(rx::kCtlTimeMask));
    bytes_.push_back(static_cast<std::uint8_t>(d.size()));
    bytes_.push_back(static_cast<std::uint8_t>(first | faults));
    bytes_.insert(bytes_.end(), d.begin(), d.end());
    mono_ += first * rx::kTimeStepUs;
    if (steps > first) Wait(steps - first, faults);
    return *this;
  }
  Scenario& Send(std::initializer_list<mav::Message> ms, int steps = 0, std::uint8_t faults = 0) {
    Bytes d;
    for (const auto& m : ms) {
      const Bytes f = Frame(m);
      d.insert(d.end(), f.begin(), f.end());
    }
    return Datagram(d, steps, faults);
  }
  Scenario& Wait(int steps, std::uint8_t faults = 0) {
    while (steps > 0) {
      const int s = std::min(steps, static_cast<int>(rx::kCtlTimeMask));
      Datagram({}, s, faults);
      steps -= s;
    }
    return *this;
  }
  const Bytes& bytes() const { return bytes_; }

 private:
  mav::Link link_;
  Bytes bytes_;
  std::int64_t mono_ = rx::kMonoStartUs;
};

mav::CommandLong Command(std::uint16_t cmd, float p1 = 0, float p2 = 0) {
  mav::CommandLong c;
  c.command = cmd;
  c.param[0] = p1;
  c.param[1] = p2;
  c.target_system = rx::kFirmwareSysid;
  c.target_component = mav::kCompIdAutopilot1;
  return c;
}

mav::Heartbeat CompanionHeartbeat() {
  mav::Heartbeat hb;
  hb.type = mav::kMavTypeOnboardController;
  hb.autopilot = mav::kMavAutopilotInvalid;
  return hb;
}

/// One message of every type the link decodes, with non-default fields.
std::vector<mav::Message> EveryMessage() {
  std::vector<mav::Message> out;
  out.push_back(CompanionHeartbeat());
  mav::SysStatus ss;
  ss.sensors_present = 0x5000800F;
  ss.voltage_battery_mv = 7400;
  ss.errors_count = {1, 2, 3, 4};
  out.push_back(ss);
  mav::HighresImu imu;
  imu.time_usec = 123456;
  imu.acc_m_s2 = {0.1f, -0.2f, 9.81f};
  imu.gyro_rad_s = {0.01f, 0.02f, 0.5f};
  imu.mag_gauss = {0.2f, -0.1f, -0.4f};
  imu.fields_updated = 0x1FF;
  imu.id = 1;
  out.push_back(imu);
  mav::ServoOutputRaw so;
  so.time_usec = 1000;
  so.servo_raw[0] = 21000;
  so.servo_raw[1] = 19000;
  so.servo_raw[9] = 1500;
  so.port = 1;
  out.push_back(so);
  out.push_back(Command(400, 1));
  mav::CommandAck ack;
  ack.command = 400;
  ack.result = mav::kResultAccepted;
  ack.progress = 100;
  ack.result_param2 = -1;
  ack.target_system = rx::kFirmwareSysid;
  ack.target_component = 1;
  out.push_back(ack);
  mav::ManualControl mc;
  mc.x = 600;
  mc.r = -300;
  mc.buttons = 1;
  mc.target = rx::kFirmwareSysid;
  mc.enabled_extensions = 1;
  mc.s = 5;
  mc.t = -5;
  out.push_back(mc);
  mav::Statustext st = mav::Statustext::Make(mav::kSeverityNotice, "companion up");
  st.id = 7;
  st.chunk_seq = 1;
  out.push_back(st);
  mav::WheelDistance wd;
  wd.time_usec = 99;
  wd.count = 2;
  wd.distance_m[0] = 1.25;
  wd.distance_m[1] = -0.5;
  out.push_back(wd);
  mav::SetActuatorControlTarget act;
  act.time_usec = 5;
  act.controls[0] = 0.3f;
  act.controls[1] = -0.25f;
  act.target_system = rx::kFirmwareSysid;
  out.push_back(act);
  mav::UgvMagHeading mh;
  mh.time_usec = 5;
  mh.heading_rad = 0.7f;
  mh.mag_x_ut = 20.0f;
  mh.mag_y_ut = -3.0f;
  mh.calibrated = 1;
  out.push_back(mh);
  mav::UgvTruth tr;
  tr.time_usec = 5;
  tr.x_m = 1.0f;
  tr.y_m = 2.0f;
  tr.psi_rad = 0.5f;
  tr.v_m_s = 0.2f;
  out.push_back(tr);
  return out;
}

std::uint32_t IdOf(const mav::Message& m) {
  std::array<std::uint8_t, mav::kMaxPayloadLen> buf{};
  return mav::EncodePayload(m, buf).msgid;
}

mav::SetActuatorControlTarget Actuator(float l, float r) {
  mav::SetActuatorControlTarget a;
  a.controls[0] = l;
  a.controls[1] = r;
  a.target_system = rx::kFirmwareSysid;
  return a;
}
mav::ManualControl Stick(std::int16_t x, std::int16_t r) {
  mav::ManualControl m;
  m.x = x;
  m.r = r;
  m.target = rx::kFirmwareSysid;
  return m;
}

void MavlinkReceive() {
  const std::string t = "mavlink_receive";
  // Most seeds have the repair and re-sign bits set, so that their mutations
  // keep valid checksums and signatures; the ones about rejected frames do not.
  constexpr std::uint8_t kCal = rx::kSetupCalibrated | rx::kSetupRepair | rx::kSetupResign;
  // Every message and every command, unsigned (no key) and signed (signing required).
  struct Variant {
    const char* tag;
    std::uint8_t setup;
    bool sign;
  };
  const Variant variants[] = {{"unsigned", rx::kPolicyNoKey, false},
                              {"signed", rx::kPolicyKeyRequired, true}};
  struct Cmd {
    const char* name;
    mav::CommandLong c;
  };
  const Cmd commands[] = {
      {"arm", Command(mav::kCmdComponentArmDisarm, 1)},
      {"disarm", Command(mav::kCmdComponentArmDisarm, 0)},
      {"mode_safe", Command(mav::kCmdDoSetMode, mav::kModeFlagCustomModeEnabled, 2)},
      {"mode_auto", Command(mav::kCmdDoSetMode, mav::kModeFlagCustomModeEnabled, 3)},
      {"mode_manual", Command(mav::kCmdDoSetMode, mav::kModeFlagCustomModeEnabled, 4)},
      {"mode_unselectable", Command(mav::kCmdDoSetMode, mav::kModeFlagCustomModeEnabled, 9)},
      {"mode_flag_auto", Command(mav::kCmdDoSetMode, mav::kModeFlagAutoEnabled)},
      {"mode_flag_manual", Command(mav::kCmdDoSetMode, mav::kModeFlagManualInputEnabled)},
      {"mode_no_flag", Command(mav::kCmdDoSetMode, 0)},
      {"calibrate_mag", Command(mav::kCmdPreflightCalibration, 0, 1)},
      {"calibrate_other", Command(mav::kCmdPreflightCalibration, 1, 0)},
      {"reboot", Command(mav::kCmdPreflightRebootShutdown, 1)},
      {"shutdown", Command(mav::kCmdPreflightRebootShutdown, 2)},
      {"unsupported", Command(31000, 1)},
  };
  for (const auto& v : variants) {
    for (const auto& m : EveryMessage()) {
      Scenario s(v.setup | kCal, v.sign);
      s.Send({CompanionHeartbeat(), m}, 8);
      Put(t, fmt::format("{}_msg_{}", v.tag, Lower(mav::MessageName(IdOf(m)))), s.bytes());
    }
    for (const auto& c : commands) {
      Scenario s(v.setup | kCal, v.sign);
      s.Send({CompanionHeartbeat()}).Send({c.c}, 4);
      Put(t, fmt::format("{}_cmd_{}", v.tag, c.name), s.bytes());
    }
    {  // Arm, RUN_AUTO, PWM targets (one out of range, one NaN), disarm, SAFE.
      Scenario s(v.setup | kCal, v.sign);
      s.Send({CompanionHeartbeat()})
          .Send({Command(mav::kCmdComponentArmDisarm, 1)}, 2)
          .Send({Command(mav::kCmdDoSetMode, mav::kModeFlagCustomModeEnabled, 3)}, 2)
          .Send({Actuator(0.3f, -0.3f), CompanionHeartbeat()}, 4)
          .Send({Actuator(2.0f, -7.5f)}, 4)
          .Send({Actuator(NAN, 0.1f)}, 4)
          .Send({Command(mav::kCmdDoSetMode, mav::kModeFlagCustomModeEnabled, 4)}, 2)
          .Send({Command(mav::kCmdComponentArmDisarm, 0)}, 2)
          .Send({Command(mav::kCmdDoSetMode, mav::kModeFlagCustomModeEnabled, 2)}, 4);
      Put(t, fmt::format("{}_drive_auto", v.tag), s.bytes());
    }
    {  // Arm, RUN_MANUAL, stick commands, reboot refused while armed.
      Scenario s(v.setup | kCal, v.sign);
      s.Send({CompanionHeartbeat(), Command(mav::kCmdComponentArmDisarm, 1)}, 1)
          .Send({Command(mav::kCmdDoSetMode, mav::kModeFlagManualInputEnabled)}, 1)
          .Send({Stick(800, 0)}, 4)
          .Send({Stick(1000, 1000), CompanionHeartbeat()}, 4)
          .Send({Stick(-32768, 32767)}, 4)
          .Send({Command(mav::kCmdPreflightRebootShutdown, 1)}, 2);
      Put(t, fmt::format("{}_drive_manual", v.tag), s.bytes());
    }
    {  // Link loss in RUN_AUTO, then a heartbeat restores SYS_SAFE.
      Scenario s(v.setup | kCal, v.sign);
      s.Send({CompanionHeartbeat(), Command(mav::kCmdComponentArmDisarm, 1)}, 1)
          .Send({Command(mav::kCmdDoSetMode, mav::kModeFlagAutoEnabled), Actuator(0.5f, 0.5f)}, 40)
          .Send({CompanionHeartbeat()}, 8)
          .Send({Command(mav::kCmdComponentArmDisarm, 1)}, 4);
      Put(t, fmt::format("{}_link_loss", v.tag), s.bytes());
    }
    {  // Calibration to the end, then arming; a second calibration refused while armed.
      Scenario s(v.setup | rx::kSetupRepair | rx::kSetupResign, v.sign);
      s.Send({CompanionHeartbeat(), Command(mav::kCmdComponentArmDisarm, 1)}, 1)
          .Send({Command(mav::kCmdPreflightCalibration, 0, 1)}, 120)
          .Send({CompanionHeartbeat(), Command(mav::kCmdComponentArmDisarm, 1)}, 2)
          .Send({Command(mav::kCmdPreflightCalibration, 0, 1)}, 2);
      Put(t, fmt::format("{}_calibration", v.tag), s.bytes());
    }
    {  // Reboot, then commands to the fresh firmware.
      Scenario s(v.setup | kCal, v.sign);
      s.Send({CompanionHeartbeat(), Command(mav::kCmdPreflightRebootShutdown, 1)}, 12)
          .Send({CompanionHeartbeat(), Command(mav::kCmdComponentArmDisarm, 1)}, 4);
      Put(t, fmt::format("{}_reboot", v.tag), s.bytes());
    }
    {  // Magnetometer and IMU faults while driving, recovery, arming again.
      Scenario s(v.setup | kCal, v.sign);
      s.Send({CompanionHeartbeat(), Command(mav::kCmdComponentArmDisarm, 1)}, 1)
          .Send({Command(mav::kCmdDoSetMode, mav::kModeFlagCustomModeEnabled, 3),
                 Actuator(0.2f, 0.2f)},
                4, rx::kCtlMagOffline)
          .Send({CompanionHeartbeat(), Command(mav::kCmdComponentArmDisarm, 1)}, 4,
                rx::kCtlImuOffline)
          .Send({CompanionHeartbeat()}, 60)
          .Send({CompanionHeartbeat(), Command(mav::kCmdComponentArmDisarm, 1)}, 4);
      Put(t, fmt::format("{}_sensor_fault", v.tag), s.bytes());
    }
    {  // Every message in datagrams of its own, nothing repaired.
      Scenario s(v.setup | rx::kSetupCalibrated, v.sign);
      for (const auto& m : EveryMessage()) s.Send({m}, 1);
      Put(t, fmt::format("{}_every_message_as_sent", v.tag), s.bytes());
    }
    {  // Garbage around frames in one datagram, a frame split over two datagrams.
      Scenario s(v.setup | rx::kSetupCalibrated, v.sign);
      Bytes d = {0xFD, 0x09, 0x00, 0x13, 0x37, 0xFD};
      for (const auto& m : {mav::Message(CompanionHeartbeat()), mav::Message(Command(400, 1))}) {
        const Bytes f = s.Frame(m);
        d.insert(d.end(), f.begin(), f.end());
        d.push_back(0x55);
      }
      s.Datagram(d, 2);
      const Bytes f = s.Frame(Command(mav::kCmdDoSetMode, mav::kModeFlagCustomModeEnabled, 3));
      s.Datagram(Bytes(f.begin(), f.begin() + 7)).Datagram(Bytes(f.begin() + 7, f.end()), 4);
      Put(t, fmt::format("{}_garbage_and_split", v.tag), s.bytes());
    }
  }
  // Signing policy: key required, unsigned / foreign-key / replayed / stale frames.
  {
    Scenario s(rx::kPolicyKeyRequired | rx::kSetupCalibrated, true);
    mav::Link unsigned_link(CompanionConfig(false));
    mav::Link foreign(CompanionConfig(true, 1));
    const Bytes good = s.Frame(Command(400, 1));
    s.Datagram(s.FrameOf(unsigned_link, Command(400, 1)), 1)
        .Datagram(s.FrameOf(foreign, Command(400, 1)), 1)
        .Datagram(good, 1)
        .Datagram(good, 1)  // replayed
        .Send({Command(400, 0)}, 4);
    Put(t, "signed_policy_rejects", s.bytes());
  }
  {
    Scenario s(rx::kPolicyKeyRequired | rx::kSetupCalibrated | rx::kSetupRepair, true);
    s.Datagram(s.Frame(Command(400, 1), -2 * static_cast<std::int64_t>(mav::kNewStreamWindow)),
               1)  // stale
        .Send({CompanionHeartbeat()}, 2);
    Put(t, "signed_stale_stream", s.bytes());
  }
  {  // Key configured, unsigned accepted: signed, unsigned and badly signed frames.
    Scenario s(rx::kPolicyKeyOptional | rx::kSetupCalibrated | rx::kSetupRepair, true);
    mav::Link unsigned_link(CompanionConfig(false));
    mav::Link foreign(CompanionConfig(true, 1));
    s.Send({CompanionHeartbeat()}, 1)
        .Datagram(s.FrameOf(unsigned_link, Command(400, 1)), 2)
        .Datagram(s.FrameOf(foreign, Command(400, 0)), 2)
        .Datagram(s.FrameOf(unsigned_link, Command(mav::kCmdDoSetMode, mav::kModeFlagAutoEnabled)),
                  4);
    Put(t, "optional_mixed", s.bytes());
  }
  {  // No key: signed frames are accepted unverified.
    Scenario s(rx::kPolicyNoKey | rx::kSetupCalibrated | rx::kSetupRepair, false);
    mav::Link foreign(CompanionConfig(true, 1));
    s.Datagram(s.FrameOf(foreign, CompanionHeartbeat()), 1)
        .Datagram(s.FrameOf(foreign, Command(400, 1)), 4);
    Put(t, "nokey_signed_frames", s.bytes());
  }
  {  // PWM writes fail: the calibration turn never happens and times out.
    Scenario s(rx::kPolicyNoKey | rx::kSetupPwmFails | rx::kSetupRepair, false);
    s.Send({CompanionHeartbeat(), Command(mav::kCmdPreflightCalibration, 0, 1)}, 240);
    Put(t, "pwm_fails_calibration_timeout", s.bytes());
  }
  {  // Storage writes fail: the calibration result cannot be saved.
    Scenario s(rx::kPolicyNoKey | rx::kSetupStorageFails | rx::kSetupRepair, false);
    s.Send({CompanionHeartbeat(), Command(mav::kCmdPreflightCalibration, 0, 1)}, 120);
    Put(t, "storage_fails_calibration", s.bytes());
  }
}

void MavlinkParser() {
  // fuzz_mavlink_parser: byte 0 picks the piece size, the rest is the stream.
  for (const bool sign : {false, true}) {
    mav::Link link(CompanionConfig(sign));
    Bytes b = {static_cast<std::uint8_t>(sign ? 17 : 63)};
    std::uint64_t ts = rx::SigningTs(rx::kMonoStartUs);
    for (const auto& m : EveryMessage()) {
      std::array<std::uint8_t, mav::kMaxFrameLen> buf{};
      const std::size_t n = link.Pack(m, ts++, buf);
      b.insert(b.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
    }
    Put("mavlink_parser", sign ? "every_message_signed" : "every_message_unsigned", b);
  }
}

// --- Missions. ---

void Missions() {
  const std::string t = "mission";
  for (const auto& name : ugv::BuiltinMissionNames()) {
    Put(t, "builtin_" + name + ".yaml", ugv::MissionToYaml(ugv::BuiltinMission(name)));
  }
  ugv::Mission m = ugv::BuiltinMission("obstacles");
  m.name = "every-controller";
  m.obstacles.push_back({{1.0, -1.0}, 0.25});
  m.stuck.escape = true;
  for (const auto& c : ugv::ControllerNames()) {
    m.controller_settings[c] = ugv::MakeController(c, {}, m.sample_time_s)->Settings();
  }
  Put(t, "every_controller.yaml", ugv::MissionToYaml(m));
  for (const auto& e : fs::directory_iterator(fs::path(UGV_SOURCE_DIR) / "config" / "missions")) {
    const std::string text = ReadFile(e.path());
    if (text.find("\ngoal:") == std::string::npos)
      continue;  // not a mission (e.g. uncertainty.yaml)
    Put(t, "config_" + e.path().filename().string(), text);
  }
}

// --- Dataset manifests: YAML, NUL, a.csv, NUL, b.csv (fuzz_manifest.cpp). ---

std::string CsvText(const std::vector<std::string>& header,
                    const std::vector<std::vector<double>>& cols) {
  const fs::path p = Scratch() / "t.csv";
  ugv::WriteCsv(p.string(), header, cols);
  return ReadFile(p);
}

std::string ManifestSeed(const ugv::Manifest& m, const std::string& a, const std::string& b) {
  const fs::path p = Scratch() / "dataset.yaml";
  ugv::WriteManifest(p.string(), m);
  std::string s = ReadFile(p);
  s.push_back('\0');
  s += a;
  s.push_back('\0');
  s += b;
  return s;
}

void Manifests() {
  const std::string t = "manifest";
  const int n = 24;
  std::vector<double> time(n), u1(n), u2(n), y1(n), y2(n);
  for (int i = 0; i < n; ++i) {
    time[i] = 0.1 * i;
    u1[i] = 2000.0 * std::sin(0.4 * i);
    u2[i] = i < n / 2 ? 3000.0 : -1500.0;
    y1[i] = i == 0 ? 0.0 : 0.7 * y1[i - 1] + 1e-3 * u1[i - 1];
    y2[i] = i == 0 ? 0.0 : 0.6 * y2[i - 1] + 1e-3 * u2[i - 1];
  }
  const std::string a = CsvText({"time_s", "u1", "u2", "y1", "y2"}, {time, u1, u2, y1, y2});
  std::vector<double> y1b = y1;
  for (auto& v : y1b) v *= 1.1;
  const std::string b = CsvText({"time_s", "u1", "u2", "y1", "y2"}, {time, u1, u2, y1b, y2});

  ugv::Manifest m;
  m.sample_time_s = 0.1;
  m.time_column = "time_s";
  m.inputs = {{"u1", "us"}, {"u2", "us"}};
  m.outputs = {{"y1", "rad/s"}, {"y2", "rad/s"}};
  m.experiments = {{"e1", "a.csv", ugv::ExperimentRole::kEstimation, "constant-pwm"},
                   {"v1", "b.csv", ugv::ExperimentRole::kValidation, "joystick"}};
  m.has_seed = true;
  m.seed = 42;
  Put(t, "two_by_two", ManifestSeed(m, a, b));

  ugv::Manifest p = m;
  p.preprocessing.detrend = ugv::Preprocessing::Detrend::kLinear;
  p.preprocessing.lowpass_hz = 1.0;
  p.preprocessing.clip_outliers = 4.0;
  p.extra_yaml =
      "description: filtered\nprotocol:\n  generator: ugv record\ntwin:\n  power: "
      "{supply_voltage_v: 7.4}\n";
  Put(t, "preprocessing", ManifestSeed(p, a, b));

  ugv::Manifest s;
  s.sample_time_s = 0.1;
  s.time_column = "";
  s.inputs = {{"u1", ""}};
  s.outputs = {{"y1", ""}};
  s.experiments = {{"only", "a.csv", ugv::ExperimentRole::kEstimation, ""}};
  s.preprocessing.detrend = ugv::Preprocessing::Detrend::kConstant;
  Put(t, "one_by_one_no_time", ManifestSeed(s, CsvText({"u1", "y1"}, {u1, y1}), ""));

  // The Devastator dataset's channels, two experiments cut to 30 rows.
  const fs::path dev = fs::path(UGV_SOURCE_DIR) / "data" / "devastator";
  ugv::Manifest d = ugv::LoadManifest((dev / "dataset.yaml").string());
  d.experiments = {{"const_01", "a.csv", ugv::ExperimentRole::kEstimation, "constant-pwm"},
                   {"joystick_05", "b.csv", ugv::ExperimentRole::kValidation, "joystick"}};
  Put(t, "devastator",
      ManifestSeed(d, Head(dev / "const_01.csv", 31), Head(dev / "joystick_05.csv", 31)));
}

// --- Model files. ---

ugv::Dataset ModelData(int nu, int ny) {
  std::vector<ugv::Channel> in, out;
  for (int k = 0; k < nu; ++k) in.push_back({fmt::format("u{}", k + 1), "us"});
  for (int k = 0; k < ny; ++k) out.push_back({fmt::format("y{}", k + 1), "rad/s"});
  ugv::Dataset d(0.1, in, out);
  ugv::Rng rng(7);
  ugv::Experiment e;
  e.name = "e";
  const int n = 240;
  e.u.resize(n, nu);
  e.y = Eigen::MatrixXd::Zero(n, ny);
  for (int t = 0; t < n; ++t)
    for (int k = 0; k < nu; ++k) e.u(t, k) = rng.Uniform(-1.0, 1.0);
  for (int t = 1; t < n; ++t)
    for (int j = 0; j < ny; ++j)
      e.y(t, j) = 0.6 * e.y(t - 1, j) +
                  std::tanh(e.u(t - 1, j % nu) + 0.3 * e.u(t - 1, (j + 1) % nu)) +
                  0.01 * rng.Uniform(-1.0, 1.0);
  d.Add(std::move(e));
  return d;
}

void ModelFiles() {
  const std::string t = "model_file";
  const ugv::Dataset d = ModelData(2, 2);
  const ugv::NarxOrders o = ugv::NarxOrders::Uniform(2, 2, 1, 1, 1);
  auto save = [&](const std::string& name, const ugv::NarxModel& model) {
    const fs::path p = Scratch() / "model.json";
    ugv::SaveModel(p.string(), model, {{"generator", "fuzz_make_corpus"}});
    Put(t, name + ".json", ReadFile(p));
  };
  save("arx", ugv::FitArx(d, ugv::NarxOrders::ThesisPreset()));
  save("arx_1x1", ugv::FitArx(ModelData(1, 1), ugv::NarxOrders::Uniform(1, 1, 2, 2, 0)));
  for (const auto type : ugv::AllNonlinearityTypes()) {
    ugv::NarxFitOptions opt;
    opt.nonlinearity = type;
    opt.units = {2};
    opt.max_iterations = 2;
    opt.threads = 1;
    opt.polynomial.max_terms = 6;
    save("narx_" + ugv::ToString(type), ugv::FitNarx(d, o, opt));
  }
  // Arrays nested past the reader's depth limit (ugv::kMaxJsonDepth): refused while
  // parsing, where 100000 levels once overflowed the stack of the finiteness check.
  const std::size_t depth = ugv::kMaxJsonDepth + 20;
  Put(t, "nested_too_deep.json",
      R"({"format":"ugv-sysid-model","foo":)" + std::string(depth, '[') + std::string(depth, ']') +
          "}");
}

// --- .mat files. ---

bool WriteMat(const fs::path& p, mat_ft version, bool compress, bool every_class) {
  // A fixed header text: the default one carries the date.
  mat_t* mat =
      Mat_CreateVer(p.string().c_str(), "MATLAB MAT-file, written by fuzz_make_corpus", version);
  if (mat == nullptr) return false;
  const matio_compression z = compress ? MAT_COMPRESSION_ZLIB : MAT_COMPRESSION_NONE;
  auto write = [&](matvar_t* v) {
    if (v == nullptr) throw std::runtime_error("Mat_VarCreate failed");
    if (Mat_VarWrite(mat, v, z) != 0)
      throw std::runtime_error(fmt::format("Mat_VarWrite of {} failed", v->name));
    Mat_VarFree(v);
  };
  double x[4] = {1, 2, 3, 4};
  double m[8] = {10, 20, 30, 40, 0.5, 0.6, 0.7, 0.8};  // column-major 4x2
  size_t dx[2] = {4, 1}, dm[2] = {4, 2};
  write(Mat_VarCreate("x", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dx, x, 0));
  write(Mat_VarCreate("m", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dm, m, 0));
  if (every_class) {
    size_t d4[2] = {1, 4};
    std::int8_t i8[4] = {-1, 2, -3, 4};
    std::uint8_t u8[4] = {1, 2, 3, 255};
    std::int16_t i16[4] = {-300, 2, 3, 4};
    std::uint16_t u16[4] = {1, 2, 3, 65535};
    std::int32_t i32[4] = {-70000, 2, 3, 4};
    std::uint32_t u32[4] = {1, 2, 3, 4000000000u};
    std::int64_t i64[4] = {-1, 2, 3, 4};
    std::uint64_t u64[4] = {1, 2, 3, 4};
    float f32[4] = {0.5f, 1.5f, 2.5f, 3.5f};
    write(Mat_VarCreate("i8", MAT_C_INT8, MAT_T_INT8, 2, d4, i8, 0));
    write(Mat_VarCreate("u8", MAT_C_UINT8, MAT_T_UINT8, 2, d4, u8, 0));
    write(Mat_VarCreate("i16", MAT_C_INT16, MAT_T_INT16, 2, d4, i16, 0));
    write(Mat_VarCreate("u16", MAT_C_UINT16, MAT_T_UINT16, 2, d4, u16, 0));
    write(Mat_VarCreate("i32", MAT_C_INT32, MAT_T_INT32, 2, d4, i32, 0));
    write(Mat_VarCreate("u32", MAT_C_UINT32, MAT_T_UINT32, 2, d4, u32, 0));
    write(Mat_VarCreate("i64", MAT_C_INT64, MAT_T_INT64, 2, d4, i64, 0));
    write(Mat_VarCreate("u64", MAT_C_UINT64, MAT_T_UINT64, 2, d4, u64, 0));
    write(Mat_VarCreate("f32", MAT_C_SINGLE, MAT_T_SINGLE, 2, d4, f32, 0));
    double re[4] = {1, 2, 3, 4}, im[4] = {0, 1, 0, -1};
    mat_complex_split_t z4 = {re, im};
    write(Mat_VarCreate("z", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, d4, &z4, MAT_F_COMPLEX));
    char text[4] = {'a', 'b', 'c', 'd'};
    write(Mat_VarCreate("c", MAT_C_CHAR, MAT_T_UINT8, 2, d4, text, 0));
    double nan4[4] = {1, NAN, 3, 4};
    write(Mat_VarCreate("nan", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, d4, nan4, 0));
    size_t d1[2] = {1, 1};
    const char* fields[1] = {"f"};
    matvar_t* st = Mat_VarCreateStruct("s", 2, d1, fields, 1);
    Mat_VarSetStructFieldByName(st, "f", 0,
                                Mat_VarCreate("f", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, d4, x, 0));
    write(st);
    matvar_t* cells[1] = {Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, d4, x, 0)};
    write(Mat_VarCreate("cell", MAT_C_CELL, MAT_T_CELL, 2, d1, cells, 0));
    mat_uint32_t ir[2] = {0, 1}, jc[3] = {0, 1, 2};
    double sv[2] = {5, 6};
    mat_sparse_t sp{};
    sp.nzmax = 2;
    sp.ir = ir;
    sp.nir = 2;
    sp.jc = jc;
    sp.njc = 3;
    sp.ndata = 2;
    sp.data = sv;
    size_t d2[2] = {2, 2};
    write(Mat_VarCreate("sp", MAT_C_SPARSE, MAT_T_DOUBLE, 2, d2, &sp, MAT_F_DONT_COPY_DATA));
  }
  Mat_Close(mat);
  return true;
}

void MatFiles() {
  const std::string t = "mat";
  struct V {
    const char* name;
    mat_ft version;
    bool compress, every;
  };
  const V versions[] = {{"v4.mat", MAT_FT_MAT4, false, false},
                        {"v5.mat", MAT_FT_MAT5, false, false},
                        {"v5_every_class.mat", MAT_FT_MAT5, false, true},
                        {"v5_zlib.mat", MAT_FT_MAT5, true, true},
                        {"v73.mat", MAT_FT_MAT73, false, false}};
  for (const auto& v : versions) {
    const fs::path p = Scratch() / v.name;
    fs::remove(p);
    if (!WriteMat(p, v.version, v.compress, v.every)) {
      std::cerr << "fuzz_make_corpus: matio cannot write " << v.name << " (skipped)\n";
      continue;
    }
    Put(t, v.name, ReadFile(p));
  }
}

// --- CSV tables. ---

void CsvFiles() {
  const std::string t = "csv";
  Put(t, "written.csv",
      CsvText({"time_s", "u", "y"},
              {{0.0, 0.1, 0.2, 0.3}, {1, -2, 3.5, 1e6}, {0, 0.25, -0.125, 7}}));
  Put(t, "quoted_header_trailing_comma.csv",
      std::string("\"time_s\",\"u\",\"y\",\n0,1,2,\n0.1,3,4,\n0.2,5,6,\n"));
  Put(t, "short_column.csv", std::string("time_s,u,y,Ts\n0,1,2,0.1\n0.1,3,4,\n0.2,5,6,\n"));
  Put(t, "crlf_blank_lines.csv", std::string("time_s,u,y\r\n0,1,2\r\n\r\n0.1,3,4\r\n"));
  const fs::path data = fs::path(UGV_SOURCE_DIR) / "data";
  Put(t, "cascaded_tanks_head.csv",
      Head(data / "benchmarks" / "cascaded_tanks" / "dataBenchmark.csv", 21));
  Put(t, "devastator_head.csv", Head(data / "devastator" / "const_01.csv", 21));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_make_corpus OUT_DIR\n";
    return 2;
  }
  g_out = argv[1];
  const std::vector<std::pair<const char*, std::function<void()>>> parts = {
      {"mavlink_receive", MavlinkReceive},
      {"mavlink_parser", MavlinkParser},
      {"mission", Missions},
      {"manifest", Manifests},
      {"model_file", ModelFiles},
      {"mat", MatFiles},
      {"csv", CsvFiles}};
  int failed = 0;
  for (const auto& [name, make] : parts) {
    try {
      make();
    } catch (const std::exception& e) {
      std::cerr << "fuzz_make_corpus: " << name << ": " << e.what() << "\n";
      ++failed;
    }
  }
  fs::remove_all(Scratch());
  std::cout << "fuzz_make_corpus: " << g_files << " seeds in " << g_out.string() << "\n";
  return failed == 0 ? 0 : 1;
}
