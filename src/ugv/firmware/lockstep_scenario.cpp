#include "ugv/firmware/lockstep_scenario.h"

#include <array>
#include <cmath>
#include <numbers>
#include <random>

#include "ugv/firmware/fsm.h"
#include "ugv/firmware/lockstep.h"
#include "ugv/mavlink/link.h"

namespace ugv::firmware {

namespace {

namespace mav = ugv::mavlink;

constexpr std::int64_t kMs = 1000;
constexpr std::int64_t S(double seconds) { return static_cast<std::int64_t>(seconds * 1e6 + 0.5); }

mav::LinkConfig CompanionLink(std::optional<mav::SecretKey> key) {
  mav::LinkConfig c;
  c.sysid = 255;
  c.compid = 190;
  c.key = key;
  return c;
}

class Recorder {
 public:
  Recorder()
      : signed_(CompanionLink(kLockstepKey)),
        forger_(CompanionLink(mav::SecretKey{0x42, 0x42, 0x42})),
        plain_(CompanionLink(std::nullopt)) {
    AppendLockstepHeader(out_);
  }

  std::vector<std::uint8_t>& out() { return out_; }

  enum class Sender { kSigned, kForged, kUnsigned };
  /// Packs and records a message at t; returns the frame's bytes.
  template <class M>
  std::vector<std::uint8_t> Send(std::int64_t t, const M& m, Sender who = Sender::kSigned) {
    std::array<std::uint8_t, mav::kMaxFrameLen> buf{};
    mav::Link& link = who == Sender::kSigned ? signed_ : who == Sender::kForged ? forger_ : plain_;
    const std::uint64_t ts =
        mav::SigningTimestampFromUnixUs(kLockstepUnixOriginUs + static_cast<std::uint64_t>(t));
    const std::size_t n = link.Pack(m, ts, buf);
    std::vector<std::uint8_t> frame(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
    AppendLockstepDatagram(out_, t, frame);
    return frame;
  }
  void SendBytes(std::int64_t t, const std::vector<std::uint8_t>& frame) {
    AppendLockstepDatagram(out_, t, frame);
  }

 private:
  std::vector<std::uint8_t> out_;
  mav::Link signed_, forger_, plain_;
};

mav::CommandLong Command(std::uint16_t command, float p1 = 0, float p2 = 0) {
  mav::CommandLong c;
  c.command = command;
  c.target_system = 1;
  c.target_component = 1;
  c.param[0] = p1;
  c.param[1] = p2;
  return c;
}
mav::CommandLong SetMode(FsmState s) {
  return Command(mav::kCmdDoSetMode, static_cast<float>(mav::kModeFlagCustomModeEnabled),
                 static_cast<float>(s));
}
mav::SetActuatorControlTarget Actuators(std::int64_t t, double left, double right) {
  mav::SetActuatorControlTarget a;
  a.time_usec = static_cast<std::uint64_t>(t);
  a.target_system = 1;
  a.target_component = 1;
  a.controls[0] = static_cast<float>(left);
  a.controls[1] = static_cast<float>(right);
  return a;
}

/// The robot the sensors see: wheel speeds lag the commanded PWM; the heading
/// follows the wheels (or the calibration turn); the field is distorted.
struct Robot {
  double pwm_left = 0, pwm_right = 0;  ///< what the firmware is expected to drive
  double turn_rate = 0;                ///< imposed yaw rate (the calibration turn)
  double w_left = 0, w_right = 0, psi = 0.3;
  double counts_left = 0, counts_right = 0;
  void Step(double dt) {
    const double tau = 0.15, gain = 16.0 / 20000.0;  // rad/s per us of PWM
    w_left += dt / tau * (gain * pwm_left - w_left);
    w_right += dt / tau * (gain * pwm_right - w_right);
    const double r = 0.025, b = 0.19;
    psi += dt * (turn_rate + r * (w_right - w_left) / b);
    counts_left += w_left * dt * 1920.0 / (2 * std::numbers::pi);
    counts_right += w_right * dt * 1920.0 / (2 * std::numbers::pi);
  }
  double yaw_rate() const { return turn_rate + 0.025 * (w_right - w_left) / 0.19; }
};

// The robot driven as the scenario's commands drive it, one 10 ms step, and
// what its sensors read then (draws from `noise` in a fixed order).
LockstepSensors Sense(Robot& robot, std::int64_t t, double ts, bool auto1, std::mt19937_64& rng,
                      std::normal_distribution<double>& noise) {
  robot.turn_rate = (t >= S(2.02) && t < S(6.0)) ? 2.0 : 0.0;
  const bool armed_auto = (t >= S(6.62) && t < S(10.5)) || (t >= S(11.62) && t < S(12.5));
  if (armed_auto) {
    robot.pwm_left = 20000.0 * (auto1 ? 0.30 + 0.10 * std::sin(ts) : -0.25);
    robot.pwm_right = 20000.0 * (auto1 ? 0.30 + 0.10 * std::cos(1.3 * ts) : 0.35);
  } else if (t >= S(14.62) && t < S(16.2)) {
    robot.pwm_left = 6000.0;
    robot.pwm_right = 8000.0;
  } else {
    robot.pwm_left = robot.pwm_right = 0.0;
  }
  robot.Step(0.01);
  LockstepSensors s;
  s.encoders.counts_per_rev = 1920.0;
  s.encoders.left_counts = static_cast<std::int64_t>(std::floor(robot.counts_left));
  s.encoders.right_counts = static_cast<std::int64_t>(std::floor(robot.counts_right));
  s.encoders.left_rad_s = robot.w_left + 0.01 * noise(rng);
  s.encoders.right_rad_s = robot.w_right + 0.01 * noise(rng);
  s.imu.gyro_rad_s[0] = 0.002 * noise(rng);
  s.imu.gyro_rad_s[1] = 0.002 * noise(rng);
  s.imu.gyro_rad_s[2] = robot.yaw_rate() + 0.002 * noise(rng);
  s.imu.accel_m_s2[0] = 0.05 * noise(rng);
  s.imu.accel_m_s2[1] = 0.05 * noise(rng);
  s.imu.accel_m_s2[2] = 9.81 + 0.05 * noise(rng);
  // Earth's horizontal field (28 uT) in the body frame, soft iron (1.15, 0.88
  // with a 0.2 rad tilt of the axes), hard iron (12, -7) uT, noise 0.3 uT.
  const double bx = 28.0 * std::cos(robot.psi), by = -28.0 * std::sin(robot.psi);
  const double c = std::cos(0.2), sn = std::sin(0.2);
  const double u = c * bx - sn * by, v = sn * bx + c * by;
  const double sx = 1.15 * u, sy = 0.88 * v;
  s.mag.field_ut[0] = 12.0 + c * sx + sn * sy + 0.3 * noise(rng);
  s.mag.field_ut[1] = -7.0 - sn * sx + c * sy + 0.3 * noise(rng);
  s.mag.field_ut[2] = -40.0 + 0.3 * noise(rng);
  s.mag_online = !(t >= S(12.5) && t < S(12.8));
  if (t == S(17.205)) s.imu.gyro_rad_s[2] = std::nan("");
  return s;
}

}  // namespace

std::vector<std::uint8_t> MakeLockstepScenario(const LockstepScenarioOptions& options) {
  Recorder rec;
  Robot robot;
  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  using Sender = Recorder::Sender;
  std::vector<std::uint8_t> to_replay;

  const std::int64_t t_start = S(1.0), t_end = S(19.5);
  // The robot at rest when the firmware starts (the replay starts at the first record).
  {
    LockstepSensors rest;
    rest.encoders.counts_per_rev = 1920.0;
    rest.imu.accel_m_s2[2] = 9.81;
    rest.mag.field_ut[0] = 12.0 + 28.0 * std::cos(robot.psi);
    rest.mag.field_ut[1] = -7.0 - 28.0 * std::sin(robot.psi);
    rest.mag.field_ut[2] = -40.0;
    AppendLockstepSensors(rec.out(), t_start, rest);
  }
  for (std::int64_t t = t_start; t <= t_end; t += kMs) {
    const double ts = static_cast<double>(t) * 1e-6;
    // --- What the companion sends (the expected firmware reaction in comments). ---
    const bool link_silent =
        t >= S(10.0) && t < S(11.2);  // link loss: failsafe 0.5 s after the last command
    if (!link_silent && t >= S(1.1) && (t - S(1.1)) % S(0.25) == 0) rec.Send(t, mav::Heartbeat{});
    if (t == S(1.3)) rec.Send(t, mav::Heartbeat{}, Sender::kUnsigned);  // dropped: unsigned
    if (t == S(1.5))
      rec.Send(t, Command(mav::kCmdComponentArmDisarm, 1));  // denied: not calibrated
    if (t == S(2.0))
      rec.Send(t, Command(mav::kCmdPreflightCalibration, 0, 1));  // calibration starts
    if (t == S(6.5)) rec.Send(t, SetMode(FsmState::kRunAuto));
    if (t == S(6.6)) rec.Send(t, Command(mav::kCmdComponentArmDisarm, 1));  // armed
    const bool auto1 = t >= S(6.7) && t < S(10.0), auto2 = t >= S(11.7) && t < S(13.0);
    if ((auto1 || auto2) && (t - S(6.7)) % S(0.02) == 0) {
      const double l = auto1 ? 0.30 + 0.10 * std::sin(ts) : -0.25,
                   r = auto1 ? 0.30 + 0.10 * std::cos(1.3 * ts) : 0.35;
      const std::vector<std::uint8_t> frame = rec.Send(t, Actuators(t, l, r));
      if (t == S(7.5)) to_replay = frame;
    }
    if (t == S(8.0))
      rec.Send(t, Command(mav::kCmdComponentArmDisarm, 0),
               Sender::kForged);                   // dropped: bad signature
    if (t == S(8.5)) rec.SendBytes(t, to_replay);  // dropped: replayed
    if (t == S(9.0))
      rec.Send(t, Command(mav::kCmdComponentArmDisarm, 0), Sender::kUnsigned);  // dropped: unsigned
    if (t == S(9.3))
      rec.Send(t, Command(mav::kCmdDoSetMode, 1, 7));  // denied: mode 7 not selectable
    if (t == S(11.5)) rec.Send(t, SetMode(FsmState::kRunAuto));
    if (t == S(11.6)) rec.Send(t, Command(mav::kCmdComponentArmDisarm, 1));
    // Magnetometer offline 12.5-12.8 s while armed: FAILSAFE_SENSOR, recovered ~13.8 s.
    if (t == S(14.5)) rec.Send(t, SetMode(FsmState::kRunManual));
    if (t == S(14.6)) rec.Send(t, Command(mav::kCmdComponentArmDisarm, 1));
    if (t >= S(14.7) && t < S(16.0) && (t - S(14.7)) % S(0.05) == 0) {
      mav::ManualControl mc;
      mc.target = 1;
      mc.x = static_cast<std::int16_t>(600 - static_cast<int>(200 * std::sin(3 * ts)));
      mc.r = -250;
      rec.Send(t, mc);
    }
    if (t == S(16.2)) rec.Send(t, Command(mav::kCmdComponentArmDisarm, 0));
    if (t == S(16.3)) rec.Send(t, SetMode(FsmState::kSafe));
    // IMU gyro non-finite at 17.2 s (in SYS_SAFE): FAILSAFE_SENSOR, recovered ~18.2 s.
    if (t == S(18.8))
      rec.Send(t, Command(mav::kCmdPreflightRebootShutdown, 1));  // reboot 0.2 s later

    // --- What the sensors read, every 10 ms between the firmware's samples. ---
    if ((t - t_start) % (10 * kMs) == 5 * kMs) {
      const LockstepSensors s = Sense(robot, t, ts, auto1, rng, noise);
      AppendLockstepSensors(rec.out(), t, s);
    }
  }
  AppendLockstepEnd(rec.out(), t_end);
  return std::move(rec.out());
}

}  // namespace ugv::firmware
