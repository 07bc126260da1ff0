#pragma once
// The MAVLink messages of the UGV link: ids, CRC_EXTRA and layouts from
// MAVLink's common.xml, plus two messages of a small project dialect
// ("ugv", ids 52000-52001) where no common message fits (docs/firmware.md).
//
// Each message is one struct with one field description (codec.h), from
// which its wire layout, CRC_EXTRA (static_assert-ed equal to the published
// value), encoder and decoder are generated; the Message variant is the one
// list of messages the id dispatch is generated from.
//
// Wire order: base fields sorted by type size (largest first, stable), then
// extension fields in XML order. Encoding writes all fields (frame.h truncates
// trailing zeros); decoding reads missing bytes as zero.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "ugv/mavlink/codec.h"
#include "ugv/mavlink/crc.h"
#include "ugv/mavlink/frame.h"

namespace ugv::mavlink {

// --- Enumerations used by the link (values from common.xml / minimal.xml). ---
enum MavType : std::uint8_t {
  kMavTypeGcs = 6,
  kMavTypeGroundRover = 10,
  kMavTypeOnboardController = 18
};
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
//
// Each message is described once, in its Fields() (codec.h): the wire name of
// every field in definition order (common.xml, or the dialect in
// docs/firmware.md) and the member that holds it. kCrcExtra is the published
// value; CheckMessage (below, at the Message list) static_asserts it equal to
// the CRC_EXTRA of the description, which pins names, types and order of every
// base field. Members may be named for the project (units, arrays) as long as
// the description maps them to the wire names.
//
// Adding a message: a struct with kId, kName, kCrcExtra, its members and
// Fields(), and one entry in the Message variant (docs/firmware.md).

struct Heartbeat {
  static constexpr std::uint32_t kId = 0;
  static constexpr std::string_view kName = "HEARTBEAT";
  static constexpr std::uint8_t kCrcExtra = 50;
  std::uint32_t custom_mode = 0;
  std::uint8_t type = kMavTypeGroundRover;
  std::uint8_t autopilot = kMavAutopilotGeneric;
  std::uint8_t base_mode = 0;
  std::uint8_t system_status = kMavStateStandby;
  std::uint8_t mavlink_version = kMavlinkVersion;
  static constexpr auto Fields() {
    using M = Heartbeat;
    return FieldList(Base(Field<&M::type>("type"), Field<&M::autopilot>("autopilot"),
                          Field<&M::base_mode>("base_mode"), Field<&M::custom_mode>("custom_mode"),
                          Field<&M::system_status>("system_status"),
                          Field<&M::mavlink_version>("mavlink_version")));
  }
};

struct SysStatus {
  static constexpr std::uint32_t kId = 1;
  static constexpr std::string_view kName = "SYS_STATUS";
  static constexpr std::uint8_t kCrcExtra = 124;
  std::uint32_t sensors_present = 0, sensors_enabled = 0, sensors_health = 0;
  std::uint16_t load_permille = 0;                ///< [0.1 %]
  std::uint16_t voltage_battery_mv = UINT16_MAX;  ///< UINT16_MAX = unknown
  std::int16_t current_battery_ca = -1;           ///< [10 mA], -1 = unknown
  std::uint16_t drop_rate_comm = 0;               ///< [0.01 %]
  std::uint16_t errors_comm = 0;
  std::array<std::uint16_t, 4> errors_count{};
  std::int8_t battery_remaining_pct = -1;
  /// The extended sensor bitmasks (extensions) are not used: not sent, and
  /// ignored when a sender includes them.
  static constexpr auto Fields() {
    using M = SysStatus;
    return FieldList(
        Base(Field<&M::sensors_present>("onboard_control_sensors_present"),
             Field<&M::sensors_enabled>("onboard_control_sensors_enabled"),
             Field<&M::sensors_health>("onboard_control_sensors_health"),
             Field<&M::load_permille>("load"), Field<&M::voltage_battery_mv>("voltage_battery"),
             Field<&M::current_battery_ca>("current_battery"),
             Field<&M::battery_remaining_pct>("battery_remaining"),
             Field<&M::drop_rate_comm>("drop_rate_comm"), Field<&M::errors_comm>("errors_comm"),
             Elements<&M::errors_count>("errors_count1", "errors_count2", "errors_count3",
                                        "errors_count4")));
  }
};

/// Raw IMU data in SI units (the firmware's raw gyro, accelerometer, magnetometer).
struct HighresImu {
  static constexpr std::uint32_t kId = 105;
  static constexpr std::string_view kName = "HIGHRES_IMU";
  static constexpr std::uint8_t kCrcExtra = 93;
  std::uint64_t time_usec = 0;
  std::array<float, 3> acc_m_s2{};    ///< xacc, yacc, zacc
  std::array<float, 3> gyro_rad_s{};  ///< xgyro, ygyro, zgyro
  std::array<float, 3> mag_gauss{};   ///< xmag, ymag, zmag (1 gauss = 100 µT)
  float abs_pressure_hpa = 0, diff_pressure_hpa = 0, pressure_alt_m = 0, temperature_degc = 0;
  std::uint16_t fields_updated = 0;  ///< HIGHRES_IMU_UPDATED_FLAGS bits
  std::uint8_t id = 0;               ///< extension
  static constexpr auto Fields() {
    using M = HighresImu;
    return FieldList(
        Base(Field<&M::time_usec>("time_usec"), Elements<&M::acc_m_s2>("xacc", "yacc", "zacc"),
             Elements<&M::gyro_rad_s>("xgyro", "ygyro", "zgyro"),
             Elements<&M::mag_gauss>("xmag", "ymag", "zmag"),
             Field<&M::abs_pressure_hpa>("abs_pressure"),
             Field<&M::diff_pressure_hpa>("diff_pressure"),
             Field<&M::pressure_alt_m>("pressure_alt"), Field<&M::temperature_degc>("temperature"),
             Field<&M::fields_updated>("fields_updated")),
        Extensions(Field<&M::id>("id")));
  }
};

struct ServoOutputRaw {
  static constexpr std::uint32_t kId = 36;
  static constexpr std::string_view kName = "SERVO_OUTPUT_RAW";
  static constexpr std::uint8_t kCrcExtra = 222;
  std::uint32_t time_usec = 0;
  std::array<std::uint16_t, 16> servo_raw{};  ///< servo1..8 base, servo9..16 extension
  std::uint8_t port = 0;
  static constexpr auto Fields() {
    using M = ServoOutputRaw;
    return FieldList(
        Base(Field<&M::time_usec>("time_usec"), Field<&M::port>("port"),
             Elements<&M::servo_raw, 0>("servo1_raw", "servo2_raw", "servo3_raw", "servo4_raw",
                                        "servo5_raw", "servo6_raw", "servo7_raw", "servo8_raw")),
        Extensions(Elements<&M::servo_raw, 8>("servo9_raw", "servo10_raw", "servo11_raw",
                                              "servo12_raw", "servo13_raw", "servo14_raw",
                                              "servo15_raw", "servo16_raw")));
  }
};

struct CommandLong {
  static constexpr std::uint32_t kId = 76;
  static constexpr std::string_view kName = "COMMAND_LONG";
  static constexpr std::uint8_t kCrcExtra = 152;
  std::array<float, 7> param{};
  std::uint16_t command = 0;
  std::uint8_t target_system = 0, target_component = 0, confirmation = 0;
  static constexpr auto Fields() {
    using M = CommandLong;
    return FieldList(Base(
        Field<&M::target_system>("target_system"), Field<&M::target_component>("target_component"),
        Field<&M::command>("command"), Field<&M::confirmation>("confirmation"),
        Elements<&M::param>("param1", "param2", "param3", "param4", "param5", "param6", "param7")));
  }
};

struct CommandAck {
  static constexpr std::uint32_t kId = 77;
  static constexpr std::string_view kName = "COMMAND_ACK";
  static constexpr std::uint8_t kCrcExtra = 143;
  std::uint16_t command = 0;
  std::uint8_t result = 0;
  std::uint8_t progress = 0;                             ///< extension
  std::int32_t result_param2 = 0;                        ///< extension
  std::uint8_t target_system = 0, target_component = 0;  ///< extension
  static constexpr auto Fields() {
    using M = CommandAck;
    return FieldList(
        Base(Field<&M::command>("command"), Field<&M::result>("result")),
        Extensions(Field<&M::progress>("progress"), Field<&M::result_param2>("result_param2"),
                   Field<&M::target_system>("target_system"),
                   Field<&M::target_component>("target_component")));
  }
};

/// Joystick input: x forward, r yaw (positive = turn right, as a stick), -1000..1000.
struct ManualControl {
  static constexpr std::uint32_t kId = 69;
  static constexpr std::string_view kName = "MANUAL_CONTROL";
  static constexpr std::uint8_t kCrcExtra = 243;
  std::int16_t x = 0, y = 0, z = 0, r = 0;
  std::uint16_t buttons = 0;
  std::uint8_t target = 0;
  std::uint16_t buttons2 = 0;           ///< extension
  std::uint8_t enabled_extensions = 0;  ///< extension
  std::int16_t s = 0, t = 0;            ///< extension
  /// The later extensions aux1..aux6 are not used (ignored when received).
  static constexpr auto Fields() {
    using M = ManualControl;
    return FieldList(Base(Field<&M::target>("target"), Field<&M::x>("x"), Field<&M::y>("y"),
                          Field<&M::z>("z"), Field<&M::r>("r"), Field<&M::buttons>("buttons")),
                     Extensions(Field<&M::buttons2>("buttons2"),
                                Field<&M::enabled_extensions>("enabled_extensions"),
                                Field<&M::s>("s"), Field<&M::t>("t")));
  }
};

struct Statustext {
  static constexpr std::uint32_t kId = 253;
  static constexpr std::string_view kName = "STATUSTEXT";
  static constexpr std::uint8_t kCrcExtra = 83;
  std::uint8_t severity = kSeverityInfo;
  std::array<char, 50> text{};  ///< not NUL-terminated when all 50 are used
  std::uint16_t id = 0;         ///< extension: 0 = the whole text, else the id shared by its chunks
  std::uint8_t chunk_seq = 0;   ///< extension: index of this chunk (from 0)
  /// Copies (and truncates to 50 characters) `s`; SplitStatustext sends longer texts whole.
  static Statustext Make(std::uint8_t severity, std::string_view s);
  std::string_view view() const;
  /// Whether the text field holds a NUL: for a chunk, the last one of its text.
  bool has_terminator() const;
  static constexpr auto Fields() {
    using M = Statustext;
    return FieldList(Base(Field<&M::severity>("severity"), Field<&M::text>("text")),
                     Extensions(Field<&M::id>("id"), Field<&M::chunk_seq>("chunk_seq")));
  }
};

/// Wheel encoders: distance[0] = left, distance[1] = right sprocket travel [m].
struct WheelDistance {
  static constexpr std::uint32_t kId = 9000;
  static constexpr std::string_view kName = "WHEEL_DISTANCE";
  static constexpr std::uint8_t kCrcExtra = 113;
  std::uint64_t time_usec = 0;
  std::array<double, 16> distance_m{};
  std::uint8_t count = 0;
  static constexpr auto Fields() {
    using M = WheelDistance;
    return FieldList(Base(Field<&M::time_usec>("time_usec"), Field<&M::count>("count"),
                          Field<&M::distance_m>("distance")));
  }
};

/// The auto-mode PWM command: controls[0] = PWM_L / 20000, controls[1] = PWM_R / 20000
/// (normalised duty, sign = direction), group_mlx = 0.
struct SetActuatorControlTarget {
  static constexpr std::uint32_t kId = 139;
  static constexpr std::string_view kName = "SET_ACTUATOR_CONTROL_TARGET";
  static constexpr std::uint8_t kCrcExtra = 168;
  std::uint64_t time_usec = 0;
  std::array<float, 8> controls{};
  std::uint8_t group_mlx = 0, target_system = 0, target_component = 0;
  static constexpr auto Fields() {
    using M = SetActuatorControlTarget;
    return FieldList(Base(Field<&M::time_usec>("time_usec"), Field<&M::group_mlx>("group_mlx"),
                          Field<&M::target_system>("target_system"),
                          Field<&M::target_component>("target_component"),
                          Field<&M::controls>("controls")));
  }
};

/// Dialect "ugv": calibrated magnetometer heading.
/// heading_rad = atan2(-m_y, m_x) of the calibrated horizontal field m: the body
/// heading relative to magnetic north, counter-clockwise positive (docs/conventions.md), so
/// psi = heading_rad + psi_north in the world frame.
struct UgvMagHeading {
  static constexpr std::uint32_t kId = 52000;
  static constexpr std::string_view kName = "UGV_MAG_HEADING";
  static constexpr std::uint8_t kCrcExtra = 223;  ///< the dialect's value (docs/firmware.md)
  std::uint64_t time_usec = 0;
  float heading_rad = 0;             ///< NaN when uncalibrated
  float mag_x_ut = 0, mag_y_ut = 0;  ///< calibrated horizontal field [µT]
  std::uint8_t calibrated = 0;
  static constexpr auto Fields() {
    using M = UgvMagHeading;
    return FieldList(Base(Field<&M::time_usec>("time_usec"), Field<&M::heading_rad>("heading_rad"),
                          Field<&M::mag_x_ut>("mag_x_ut"), Field<&M::mag_y_ut>("mag_y_ut"),
                          Field<&M::calibrated>("calibrated")));
  }
};

/// Dialect "ugv": ground truth of the digital twin (software-in-the-loop only),
/// so a harness can score an estimator against the real pose.
struct UgvTruth {
  static constexpr std::uint32_t kId = 52001;
  static constexpr std::string_view kName = "UGV_TRUTH";
  static constexpr std::uint8_t kCrcExtra = 91;  ///< the dialect's value (docs/firmware.md)
  std::uint64_t time_usec = 0;
  float x_m = 0, y_m = 0, psi_rad = 0, v_m_s = 0, omega_rad_s = 0;
  float omega_left_rad_s = 0, omega_right_rad_s = 0;
  static constexpr auto Fields() {
    using M = UgvTruth;
    return FieldList(Base(Field<&M::time_usec>("time_usec"), Field<&M::x_m>("x_m"),
                          Field<&M::y_m>("y_m"), Field<&M::psi_rad>("psi_rad"),
                          Field<&M::v_m_s>("v_m_s"), Field<&M::omega_rad_s>("omega_rad_s"),
                          Field<&M::omega_left_rad_s>("omega_left_rad_s"),
                          Field<&M::omega_right_rad_s>("omega_right_rad_s")));
  }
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

/// The messages of the link: the one list from which decoding by id, the
/// parser's CRC_EXTRA lookup, the names and encoding are generated. A message
/// is added here and nowhere else (besides its struct above).
using Message = std::variant<Heartbeat, SysStatus, HighresImu, ServoOutputRaw, CommandLong,
                             CommandAck, ManualControl, Statustext, WheelDistance,
                             SetActuatorControlTarget, UgvMagHeading, UgvTruth>;

namespace detail {

template <class V>
struct MessageList;
template <class... Ms>
struct MessageList<std::variant<Ms...>> {
  static constexpr bool kDescriptionsChecked = (CheckMessage<Ms>() && ...);
  static constexpr bool kIdsUnique = [] {
    const std::array<std::uint32_t, sizeof...(Ms)> ids{Ms::kId...};
    for (std::size_t i = 0; i < ids.size(); ++i) {
      for (std::size_t j = i + 1; j < ids.size(); ++j) {
        if (ids[i] == ids[j]) return false;
      }
    }
    return true;
  }();
  static constexpr bool kTriviallyCopyable = (std::is_trivially_copyable_v<Ms> && ...);
  template <class T>
  static constexpr bool kContains = (std::is_same_v<T, Ms> || ...);

  /// Calls f(std::type_identity<M>{}) for the message M with id `msgid`;
  /// false when the id is not in the list.
  template <class F>
  static bool VisitId(std::uint32_t msgid, F&& f) {
    return ((msgid == Ms::kId && (f(std::type_identity<Ms>{}), true)) || ...);
  }
};

}  // namespace detail

static_assert(detail::MessageList<Message>::kDescriptionsChecked);
static_assert(detail::MessageList<Message>::kIdsUnique, "two messages of the list share an id");
static_assert(detail::MessageList<Message>::kTriviallyCopyable,
              "messages are plain structs: the codec copies their bytes");

/// One of the Message alternatives (a message struct above).
template <class T>
concept MessageType = detail::MessageList<Message>::kContains<T>;

/// Calls f(std::type_identity<M>{}) for the listed message M with id `msgid`;
/// returns false when no listed message has it.
template <class F>
bool VisitMessageId(std::uint32_t msgid, F&& f) {
  return detail::MessageList<Message>::VisitId(msgid, std::forward<F>(f));
}

/// Calls f(m) with the alternative `message` holds and returns its result:
/// a chain of index tests that inlines f per message. std::visit would call
/// through a table of function pointers (libstdc++ does beyond 11
/// alternatives): an indirect call per packed message.
template <std::size_t I = 0, class F>
decltype(auto) VisitMessage(const Message& message, F&& f) {
  if constexpr (I + 1 == std::variant_size_v<Message>) {
    // A Message of trivially copyable structs is never valueless: this holds.
    return f(std::get<I>(message));
  } else {
    if (const auto* m = std::get_if<I>(&message)) return f(*m);
    return VisitMessage<I + 1>(message, std::forward<F>(f));
  }
}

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
/// The same for a message of known type, without going through the variant.
template <MessageType M>
EncodedPayload EncodePayload(const M& m, std::span<std::uint8_t, kMaxPayloadLen> buf) {
  EncodeFields(m, buf.data());
  return {M::kId, M::kCrcExtra, Layout<M>::kMaxLength};
}

}  // namespace ugv::mavlink
