#pragma once
// The MAVLink messages of the UGV link: ids, CRC_EXTRA and layouts from
// MAVLink's common.xml, plus two messages of a small project dialect
// ("ugv", ids 52000-52001) where no common message fits (docs/firmware.md).
//
// Each CRC_EXTRA is computed at compile time from the field list in wire
// order (crc.h) and static_assert-ed equal to the common.xml value, which
// checks names, types and order of every base field.
//
// Wire order: base fields sorted by type size (largest first, stable), then
// extension fields in XML order. Encode writes all fields (frame.h truncates
// trailing zeros); Decode reads missing bytes as zero.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "ugv/mavlink/crc.h"
#include "ugv/mavlink/frame.h"
#include "ugv/mavlink/payload.h"

namespace ugv::mavlink {

// --- Enumerations used by the link (values from common.xml / minimal.xml). ---
enum MavType : std::uint8_t { kMavTypeGcs = 6, kMavTypeGroundRover = 10, kMavTypeOnboardController = 18 };
enum MavAutopilot : std::uint8_t { kMavAutopilotGeneric = 0, kMavAutopilotInvalid = 8 };
enum MavModeFlag : std::uint8_t {
  kModeFlagCustomModeEnabled = 1,
  kModeFlagTestEnabled = 2,
  kModeFlagAutoEnabled = 4,
  kModeFlagGuidedEnabled = 8,
  kModeFlagStabilizeEnabled = 16,
  kModeFlagHilEnabled = 32,
  kModeFlagManualInputEnabled = 64,
  kModeFlagSafetyArmed = 128,
};
enum MavState : std::uint8_t {
  kMavStateUninit = 0,
  kMavStateBoot = 1,
  kMavStateCalibrating = 2,
  kMavStateStandby = 3,
  kMavStateActive = 4,
  kMavStateCritical = 5,
  kMavStateEmergency = 6,
};
enum MavResult : std::uint8_t {
  kResultAccepted = 0,
  kResultTemporarilyRejected = 1,
  kResultDenied = 2,
  kResultUnsupported = 3,
  kResultFailed = 4,
  kResultInProgress = 5,
};
enum MavSeverity : std::uint8_t {
  kSeverityEmergency = 0,
  kSeverityAlert = 1,
  kSeverityCritical = 2,
  kSeverityError = 3,
  kSeverityWarning = 4,
  kSeverityNotice = 5,
  kSeverityInfo = 6,
  kSeverityDebug = 7,
};
enum MavCmd : std::uint16_t {
  kCmdDoSetMode = 176,
  kCmdPreflightCalibration = 241,
  kCmdPreflightRebootShutdown = 246,
  kCmdComponentArmDisarm = 400,
};
/// MAV_SYS_STATUS_SENSOR bits used by the firmware.
enum MavSysStatusSensor : std::uint32_t {
  kSensor3dGyro = 1u << 0,
  kSensor3dAccel = 1u << 1,
  kSensor3dMag = 1u << 2,
  kSensorMotorOutputs = 1u << 15,
  kSensorLogging = 1u << 24,
  kSensorPrearmCheck = 1u << 28,
  kSensorPropulsion = 1u << 30,  ///< used for the wheel encoders (the drive's feedback)
};
inline constexpr std::uint8_t kMavlinkVersion = 3;
inline constexpr std::uint8_t kCompIdAutopilot1 = 1;

// --- Messages. ---

struct Heartbeat {
  static constexpr std::uint32_t kId = 0;
  static constexpr std::uint8_t kCrcExtra = ComputeCrcExtra(
      "HEARTBEAT", {{"uint32_t", "custom_mode"}, {"uint8_t", "type"}, {"uint8_t", "autopilot"},
                    {"uint8_t", "base_mode"}, {"uint8_t", "system_status"}, {"uint8_t", "mavlink_version"}});
  static_assert(kCrcExtra == 50);
  std::uint32_t custom_mode = 0;
  std::uint8_t type = kMavTypeGroundRover;
  std::uint8_t autopilot = kMavAutopilotGeneric;
  std::uint8_t base_mode = 0;
  std::uint8_t system_status = kMavStateStandby;
  std::uint8_t mavlink_version = kMavlinkVersion;
  void Encode(PayloadWriter& w) const;
  static Heartbeat Decode(PayloadReader& r);
};

struct SysStatus {
  static constexpr std::uint32_t kId = 1;
  static constexpr std::uint8_t kCrcExtra = ComputeCrcExtra(
      "SYS_STATUS",
      {{"uint32_t", "onboard_control_sensors_present"}, {"uint32_t", "onboard_control_sensors_enabled"},
       {"uint32_t", "onboard_control_sensors_health"}, {"uint16_t", "load"},
       {"uint16_t", "voltage_battery"}, {"int16_t", "current_battery"}, {"uint16_t", "drop_rate_comm"},
       {"uint16_t", "errors_comm"}, {"uint16_t", "errors_count1"}, {"uint16_t", "errors_count2"},
       {"uint16_t", "errors_count3"}, {"uint16_t", "errors_count4"}, {"int8_t", "battery_remaining"}});
  static_assert(kCrcExtra == 124);
  std::uint32_t sensors_present = 0, sensors_enabled = 0, sensors_health = 0;
  std::uint16_t load_permille = 0;       ///< [0.1 %]
  std::uint16_t voltage_battery_mv = UINT16_MAX;  ///< UINT16_MAX = unknown
  std::int16_t current_battery_ca = -1;  ///< [10 mA], -1 = unknown
  std::uint16_t drop_rate_comm = 0;      ///< [0.01 %]
  std::uint16_t errors_comm = 0;
  std::array<std::uint16_t, 4> errors_count{};
  std::int8_t battery_remaining_pct = -1;
  void Encode(PayloadWriter& w) const;
  static SysStatus Decode(PayloadReader& r);
};

/// Raw IMU data in SI units (the firmware's raw gyro, accelerometer, magnetometer).
struct HighresImu {
  static constexpr std::uint32_t kId = 105;
  static constexpr std::uint8_t kCrcExtra = ComputeCrcExtra(
      "HIGHRES_IMU",
      {{"uint64_t", "time_usec"}, {"float", "xacc"}, {"float", "yacc"}, {"float", "zacc"},
       {"float", "xgyro"}, {"float", "ygyro"}, {"float", "zgyro"}, {"float", "xmag"},
       {"float", "ymag"}, {"float", "zmag"}, {"float", "abs_pressure"}, {"float", "diff_pressure"},
       {"float", "pressure_alt"}, {"float", "temperature"}, {"uint16_t", "fields_updated"}});
  static_assert(kCrcExtra == 93);
  std::uint64_t time_usec = 0;
  std::array<float, 3> acc_m_s2{};    ///< xacc, yacc, zacc
  std::array<float, 3> gyro_rad_s{};  ///< xgyro, ygyro, zgyro
  std::array<float, 3> mag_gauss{};   ///< xmag, ymag, zmag (1 gauss = 100 µT)
  float abs_pressure_hpa = 0, diff_pressure_hpa = 0, pressure_alt_m = 0, temperature_degc = 0;
  std::uint16_t fields_updated = 0;  ///< HIGHRES_IMU_UPDATED_FLAGS bits
  std::uint8_t id = 0;               ///< extension
  void Encode(PayloadWriter& w) const;
  static HighresImu Decode(PayloadReader& r);
};

struct ServoOutputRaw {
  static constexpr std::uint32_t kId = 36;
  static constexpr std::uint8_t kCrcExtra = ComputeCrcExtra(
      "SERVO_OUTPUT_RAW",
      {{"uint32_t", "time_usec"}, {"uint16_t", "servo1_raw"}, {"uint16_t", "servo2_raw"},
       {"uint16_t", "servo3_raw"}, {"uint16_t", "servo4_raw"}, {"uint16_t", "servo5_raw"},
       {"uint16_t", "servo6_raw"}, {"uint16_t", "servo7_raw"}, {"uint16_t", "servo8_raw"},
       {"uint8_t", "port"}});
  static_assert(kCrcExtra == 222);
  std::uint32_t time_usec = 0;
  std::array<std::uint16_t, 16> servo_raw{};  ///< servo1..8 base, servo9..16 extension
  std::uint8_t port = 0;
  void Encode(PayloadWriter& w) const;
  static ServoOutputRaw Decode(PayloadReader& r);
};

struct CommandLong {
  static constexpr std::uint32_t kId = 76;
  static constexpr std::uint8_t kCrcExtra = ComputeCrcExtra(
      "COMMAND_LONG",
      {{"float", "param1"}, {"float", "param2"}, {"float", "param3"}, {"float", "param4"},
       {"float", "param5"}, {"float", "param6"}, {"float", "param7"}, {"uint16_t", "command"},
       {"uint8_t", "target_system"}, {"uint8_t", "target_component"}, {"uint8_t", "confirmation"}});
  static_assert(kCrcExtra == 152);
  std::array<float, 7> param{};
  std::uint16_t command = 0;
  std::uint8_t target_system = 0, target_component = 0, confirmation = 0;
  void Encode(PayloadWriter& w) const;
  static CommandLong Decode(PayloadReader& r);
};

struct CommandAck {
  static constexpr std::uint32_t kId = 77;
  static constexpr std::uint8_t kCrcExtra =
      ComputeCrcExtra("COMMAND_ACK", {{"uint16_t", "command"}, {"uint8_t", "result"}});
  static_assert(kCrcExtra == 143);
  std::uint16_t command = 0;
  std::uint8_t result = 0;
  std::uint8_t progress = 0;           ///< extension
  std::int32_t result_param2 = 0;      ///< extension
  std::uint8_t target_system = 0, target_component = 0;  ///< extension
  void Encode(PayloadWriter& w) const;
  static CommandAck Decode(PayloadReader& r);
};

/// Joystick input: x forward, r yaw (positive = turn right, as a stick), -1000..1000.
struct ManualControl {
  static constexpr std::uint32_t kId = 69;
  static constexpr std::uint8_t kCrcExtra = ComputeCrcExtra(
      "MANUAL_CONTROL", {{"int16_t", "x"}, {"int16_t", "y"}, {"int16_t", "z"}, {"int16_t", "r"},
                         {"uint16_t", "buttons"}, {"uint8_t", "target"}});
  static_assert(kCrcExtra == 243);
  std::int16_t x = 0, y = 0, z = 0, r = 0;
  std::uint16_t buttons = 0;
  std::uint8_t target = 0;
  std::uint16_t buttons2 = 0;          ///< extension
  std::uint8_t enabled_extensions = 0; ///< extension
  std::int16_t s = 0, t = 0;           ///< extension
  void Encode(PayloadWriter& w) const;
  static ManualControl Decode(PayloadReader& r);
};

struct Statustext {
  static constexpr std::uint32_t kId = 253;
  static constexpr std::uint8_t kCrcExtra =
      ComputeCrcExtra("STATUSTEXT", {{"uint8_t", "severity"}, {"char", "text", 50}});
  static_assert(kCrcExtra == 83);
  std::uint8_t severity = kSeverityInfo;
  std::array<char, 50> text{};  ///< not NUL-terminated when all 50 are used
  std::uint16_t id = 0;         ///< extension: 0 = the whole text, else the id shared by its chunks
  std::uint8_t chunk_seq = 0;   ///< extension: index of this chunk (from 0)
  /// Copies (and truncates to 50 characters) `s`; SplitStatustext sends longer texts whole.
  static Statustext Make(std::uint8_t severity, std::string_view s);
  std::string_view view() const;
  /// Whether the text field holds a NUL: for a chunk, the last one of its text.
  bool has_terminator() const;
  void Encode(PayloadWriter& w) const;
  static Statustext Decode(PayloadReader& r);
};

/// Wheel encoders: distance[0] = left, distance[1] = right sprocket travel [m].
struct WheelDistance {
  static constexpr std::uint32_t kId = 9000;
  static constexpr std::uint8_t kCrcExtra = ComputeCrcExtra(
      "WHEEL_DISTANCE", {{"uint64_t", "time_usec"}, {"double", "distance", 16}, {"uint8_t", "count"}});
  static_assert(kCrcExtra == 113);
  std::uint64_t time_usec = 0;
  std::array<double, 16> distance_m{};
  std::uint8_t count = 0;
  void Encode(PayloadWriter& w) const;
  static WheelDistance Decode(PayloadReader& r);
};

/// The auto-mode PWM command: controls[0] = PWM_L / 20000, controls[1] = PWM_R / 20000
/// (normalised duty, sign = direction), group_mlx = 0.
struct SetActuatorControlTarget {
  static constexpr std::uint32_t kId = 139;
  static constexpr std::uint8_t kCrcExtra = ComputeCrcExtra(
      "SET_ACTUATOR_CONTROL_TARGET", {{"uint64_t", "time_usec"}, {"float", "controls", 8},
                                      {"uint8_t", "group_mlx"}, {"uint8_t", "target_system"},
                                      {"uint8_t", "target_component"}});
  static_assert(kCrcExtra == 168);
  std::uint64_t time_usec = 0;
  std::array<float, 8> controls{};
  std::uint8_t group_mlx = 0, target_system = 0, target_component = 0;
  void Encode(PayloadWriter& w) const;
  static SetActuatorControlTarget Decode(PayloadReader& r);
};

/// Dialect "ugv": calibrated magnetometer heading.
/// heading_rad = atan2(-m_y, m_x) of the calibrated horizontal field m: the body
/// heading relative to magnetic north, counter-clockwise positive (docs/conventions.md), so
/// psi = heading_rad + psi_north in the world frame.
struct UgvMagHeading {
  static constexpr std::uint32_t kId = 52000;
  static constexpr std::uint8_t kCrcExtra = ComputeCrcExtra(
      "UGV_MAG_HEADING", {{"uint64_t", "time_usec"}, {"float", "heading_rad"}, {"float", "mag_x_ut"},
                          {"float", "mag_y_ut"}, {"uint8_t", "calibrated"}});
  std::uint64_t time_usec = 0;
  float heading_rad = 0;  ///< NaN when uncalibrated
  float mag_x_ut = 0, mag_y_ut = 0;  ///< calibrated horizontal field [µT]
  std::uint8_t calibrated = 0;
  void Encode(PayloadWriter& w) const;
  static UgvMagHeading Decode(PayloadReader& r);
};

/// Dialect "ugv": ground truth of the digital twin (software-in-the-loop only),
/// so a harness can score an estimator against the real pose.
struct UgvTruth {
  static constexpr std::uint32_t kId = 52001;
  static constexpr std::uint8_t kCrcExtra = ComputeCrcExtra(
      "UGV_TRUTH", {{"uint64_t", "time_usec"}, {"float", "x_m"}, {"float", "y_m"}, {"float", "psi_rad"},
                    {"float", "v_m_s"}, {"float", "omega_rad_s"}, {"float", "omega_left_rad_s"},
                    {"float", "omega_right_rad_s"}});
  std::uint64_t time_usec = 0;
  float x_m = 0, y_m = 0, psi_rad = 0, v_m_s = 0, omega_rad_s = 0;
  float omega_left_rad_s = 0, omega_right_rad_s = 0;
  void Encode(PayloadWriter& w) const;
  static UgvTruth Decode(PayloadReader& r);
};

/// STATUSTEXT chunking (MAVLink 2, common.xml): a text of up to 50 characters is one
/// message with id 0; a longer text is sent as chunks of 50 characters sharing one
/// non-zero id, with chunk_seq 0, 1, ..., and the last chunk holds a NUL (a text whose
/// length is a multiple of 50 ends with an empty chunk).
inline constexpr std::size_t kStatustextChunkChars = 50;
/// Writes the chunks of `text` into `out` (id 0 for a short text, else `id`) and returns
/// how many it wrote. A text needing more chunks than `out` holds (or than chunk_seq can
/// number), or a long text with `id` 0, is cut to fit and ends with "...". Does not allocate.
std::size_t SplitStatustext(std::uint8_t severity, std::string_view text, std::uint16_t id,
                            std::span<Statustext> out);

/// The receiving side of the chunking: reassembles the texts of each sender
/// (sysid, compid) by id. A text is given out when its last chunk arrives; a missing
/// chunk is marked "..." in it. At most kMaxPending texts wait for chunks: beyond that
/// the oldest incomplete one is given out as it is (marked "..." at the end).
class StatustextAssembler {
 public:
  struct Text {
    std::uint8_t severity = kSeverityInfo;
    std::string text;
  };
  static constexpr std::size_t kMaxPending = 8;
  /// Feeds one STATUSTEXT received from (sysid, compid); returns the texts it completes
  /// (usually none or one).
  std::vector<Text> Add(std::uint8_t sysid, std::uint8_t compid, const Statustext& m);

 private:
  struct Pending {
    std::uint8_t sysid = 0, compid = 0;
    std::uint16_t id = 0;
    std::uint8_t severity = kSeverityInfo;
    unsigned next_seq = 0;
    std::string text;
    std::uint64_t started = 0;  ///< arrival order of the first chunk seen
  };
  std::vector<Pending> pending_;
  std::uint64_t arrivals_ = 0;
};

using Message = std::variant<Heartbeat, SysStatus, HighresImu, ServoOutputRaw, CommandLong,
                             CommandAck, ManualControl, Statustext, WheelDistance,
                             SetActuatorControlTarget, UgvMagHeading, UgvTruth>;

/// CRC_EXTRA of the messages above (the parser's lookup).
bool KnownCrcExtra(std::uint32_t msgid, std::uint8_t* crc_extra);
/// Name of a known message id ("HEARTBEAT"), or "UNKNOWN".
std::string_view MessageName(std::uint32_t msgid);
/// Decodes a frame of a known message; nullopt for other ids.
std::optional<Message> DecodeMessage(const FrameView& frame);
/// Encodes the payload (untruncated) into buf; returns (msgid, crc_extra, length).
struct EncodedPayload {
  std::uint32_t msgid;
  std::uint8_t crc_extra;
  std::size_t length;
};
EncodedPayload EncodePayload(const Message& m, std::span<std::uint8_t, kMaxPayloadLen> buf);

}  // namespace ugv::mavlink
