#include "record_firmware.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>

#include "command.h"
#include "ugv/client/firmware_client.h"
#include "ugv/core/error.h"
#include "ugv/io/udp_socket.h"

namespace ugv::cli {
namespace mav = ugv::mavlink;
using Steady = std::chrono::steady_clock;

namespace {

client::FirmwareClientConfig ClientConfig(const FirmwareRecordingOptions& o) {
  client::FirmwareClientConfig c;
  c.link = o.link;
  c.heartbeat_type = mav::kMavTypeGcs;
  c.wheel_radius_m = o.wheel_radius_m;
  // A recorder that stalls stops the robot: the keep-alive repeats a command only while
  // it is younger than 0.5 s, then sends PWM 0.
  c.command_timeout_s = 0.5;
  c.stop = o.stop;
  return c;
}

// How well the host kept the slots of one experiment.
struct SlotTiming {
  int late = 0;
  double worst_s = 0.0;
};

// PWM 0 until both sprockets stay slower than the rest speed; false (out.stopped_by
// says why) when the recording must stop.
template <class Problem>
bool WaitForRest(client::FirmwareClient& fw, const PlannedExperiment& e,
                 const FirmwareRecordingOptions& o, const Problem& problem,
                 FirmwareRecording& out) {
  fw.SendPwm(0.0, 0.0);
  Steady::time_point rest_since{};
  const bool at_rest = fw.WaitFor(
      [&](const client::Telemetry& t) {
        const bool still = t.wheels && std::abs(t.wheels->left_rad_s) < o.rest_speed_rad_s &&
                           std::abs(t.wheels->right_rad_s) < o.rest_speed_rad_s;
        if (!still)
          rest_since = {};
        else if (rest_since == Steady::time_point{})
          rest_since = Steady::now();
        return !problem(t).empty() || (still && Steady::now() - rest_since >=
                                                    std::chrono::duration<double>(o.rest_hold_s));
      },
      o.rest_timeout_s);
  if (const std::string p = problem(fw.telemetry()); !p.empty()) {
    out.stopped_by = p;
    return false;
  }
  if (!at_rest) {
    out.stopped_by =
        fmt::format("{}: the robot did not come to rest within {:.0f} s", e.name, o.rest_timeout_s);
    return false;
  }
  return true;
}

// One experiment from rest (see the header comment); nullopt when the recording must
// stop (out.stopped_by says why).
template <class Problem>
std::optional<FirmwareExperiment> RecordOne(client::FirmwareClient& fw, const PlannedExperiment& e,
                                            double ts, const FirmwareRecordingOptions& o,
                                            const Problem& problem, FirmwareRecording& out,
                                            SlotTiming& timing) {
  // A planned experiment's commands, or the pad's (gamepad experiments).
  const SlotCommand planned = [&e](std::size_t k, std::string*) {
    return std::optional<std::pair<double, double>>(e.pwm_us[k]);
  };
  const SlotCommand& command = e.kind == "gamepad" ? o.gamepad : planned;
  if (!command) throw std::logic_error("a gamepad experiment without a gamepad");
  if (!WaitForRest(fw, e, o, problem, out)) return std::nullopt;
  FirmwareExperiment x;
  x.name = e.name;
  x.mode = "auto";
  x.kind = e.kind;
  x.role = e.validation ? ExperimentRole::kValidation : ExperimentRole::kEstimation;
  // The slots run on the firmware's clock: slot k starts at T0 + k Ts, one Ts
  // after the latest sample at the start; its command goes out one slot ahead,
  // stamped with that time, and the firmware applies it at the actuation tick
  // nearest it (firmware.h, "Scheduled commands"). Row k is the sample taken at
  // the slot's start (the telemetry stamps a sample with the time the sensing
  // task took it), so its wheel speed is a count difference over the previous
  // slot, under the previous command, as the twin recording has it. The host's
  // latency only has to stay below one Ts.
  const client::Telemetry at_start = fw.telemetry();
  if (!at_start.wheel_distance) {
    out.stopped_by = fmt::format("{}: no WHEEL_DISTANCE from the firmware", e.name);
    return std::nullopt;
  }
  client::WheelDistanceSample prev = *at_start.wheel_distance;
  const auto ts_us = static_cast<std::uint64_t>(std::llround(ts * 1e6));
  const std::uint64_t t0_us = prev.time_us + ts_us;
  auto slot_us = [&](std::size_t k) { return t0_us + k * ts_us; };
  // Half a sensing period (10 ms) of slack: the sensing task wakes a little late.
  constexpr std::uint64_t kSlackUs = 5'000;
  std::string why;
  std::optional<std::pair<double, double>> slot = command(0, &why);
  bool whole = slot.has_value();
  if (!whole) out.stopped_by = fmt::format("{} at row 0: {}", e.name, why);
  if (slot) fw.SendPwm(slot->first, slot->second, slot_us(0));
  double last_l = 0.0, last_r = 0.0;
  for (std::size_t k = 0; whole && k < e.pwm_us.size(); ++k) {
    const std::uint64_t due_us = slot_us(k) - kSlackUs;
    fw.WaitFor(
        [&](const client::Telemetry& t) {
          return !problem(t).empty() || (t.wheel_distance && t.wheel_distance->time_us >= due_us);
        },
        o.telemetry_timeout_s + ts);
    const client::Telemetry t = fw.telemetry();
    if (std::string p = problem(t);
        !p.empty() || !t.wheel_distance || t.wheel_distance->time_us < due_us) {
      if (p.empty()) p = fmt::format("no WHEEL_DISTANCE for {:.1f} s", o.telemetry_timeout_s + ts);
      out.stopped_by = fmt::format("{} at row {}: {}", e.name, k, p);
      whole = false;
      break;
    }
    const client::WheelDistanceSample now = *t.wheel_distance;
    const double delay_s =
        1e-6 * static_cast<double>(now.time_us - std::min(now.time_us, slot_us(k)));
    timing.worst_s = std::max(timing.worst_s, delay_s);
    bool late = delay_s > o.late_slot_s;
    out.max_command_lag_s = std::max(
        out.max_command_lag_s, std::chrono::duration<double>(Steady::now() - now.received).count());
    if (now.time_us > prev.time_us) {
      const double dt = 1e-6 * static_cast<double>(now.time_us - prev.time_us);
      last_l = (now.left_m - prev.left_m) / dt / o.wheel_radius_m;
      last_r = (now.right_m - prev.right_m) / dt / o.wheel_radius_m;
    }
    prev = now;
    x.time_s.push_back(static_cast<double>(k) * ts);
    x.firmware_time_s.push_back(1e-6 * static_cast<double>(now.time_us));
    x.pwm_left_us.push_back(slot->first);
    x.pwm_right_us.push_back(slot->second);
    x.omega_left_rad_s.push_back(last_l);
    x.omega_right_rad_s.push_back(last_r);
    if (k + 1 < e.pwm_us.size()) {
      // Late too when the firmware's clock, as the newest sample shows it, has
      // already passed the next slot: that command applies on arrival.
      const auto newest = fw.telemetry().wheel_distance;
      late = late || (newest && newest->time_us + kSlackUs >= slot_us(k + 1));
      slot = command(k + 1, &why);
      if (!slot) {
        fw.SendPwm(0.0, 0.0);  // at once: nothing moves from a stale command
        out.stopped_by = fmt::format("{} at row {}: {}", e.name, k + 1, why);
        whole = false;
        break;
      }
      fw.SendPwm(slot->first, slot->second, slot_us(k + 1));
    }
    timing.late += late;
  }
  fw.SendPwm(0.0, 0.0);
  if (!whole) return std::nullopt;
  return x;
}

}  // namespace

SlotCommand GamepadSlots(::ugv::teleop::PadLink& pad) {
  auto latched = std::make_shared<bool>(true);
  return
      [&pad, latched](std::size_t k, std::string* why) -> std::optional<std::pair<double, double>> {
        const ::ugv::teleop::PadFrame f = pad.Poll(0.0);
        if (!f.present) {
          *why = "the gamepad went away";
          return std::nullopt;
        }
        for (const ::ugv::teleop::PadButton b : f.presses) {
          if (b == ::ugv::teleop::PadButton::kStop) {
            *why = "the gamepad's stop button";
            return std::nullopt;
          }
        }
        // Each experiment starts from a centred stick (the robot is at rest).
        if (k == 0) *latched = true;
        if (*latched && f.stick == ::ugv::teleop::Stick{}) *latched = false;
        return ::ugv::teleop::StickToPwm(*latched ? ::ugv::teleop::Stick{} : f.stick);
      };
}

std::vector<PlannedExperiment> WithGamepadExperiments(std::vector<PlannedExperiment> plan) {
  int n = 0;
  for (PlannedExperiment& e : plan) {
    if (e.kind != "joystick") continue;
    e.name = fmt::format("gamepad_{:02d}", ++n);
    e.kind = "gamepad";
    std::fill(e.pwm_us.begin(), e.pwm_us.end(), std::pair<double, double>{0.0, 0.0});
  }
  return plan;
}

RecordingProtocol ProtocolFromFlags(int samples, const std::string& experiments) {
  RecordingProtocol p;
  p.samples_per_experiment = samples;
  if (experiments.empty()) return p;
  const std::vector<int> n = ParseIntList(experiments, "--experiments");
  if (n.size() != 4 || *std::min_element(n.begin(), n.end()) < 0 || n[0] + n[1] + n[2] + n[3] == 0)
    throw InputError(
        fmt::format("--experiments {}: give four counts >= 0 (constant estimation, constant "
                    "validation, joystick estimation, joystick validation), not all 0",
                    experiments));
  p.constant_estimation = n[0];
  p.constant_validation = n[1];
  p.joystick_estimation = n[2];
  p.joystick_validation = n[3];
  return p;
}

FirmwareRecording RecordThroughFirmware(const std::vector<PlannedExperiment>& plan, double ts,
                                        const FirmwareRecordingOptions& o) {
  io::UdpSocket socket(io::ParseSocketAddress(o.udp_local, "--udp-local"),
                       io::ParseSocketAddress(o.udp_remote, "--udp-remote"), "--udp-local");
  client::FirmwareClient fw(socket, ClientConfig(o));
  client::StartOptions start;
  start.mode = mav::SystemMode::kRunAuto;
  start.link_wait_s = o.connect_timeout_s;
  start.progress = [](const std::string& step) { fmt::print(stderr, "ugv record: {}\n", step); };
  start.on_armed = [&] {
    fw.SendPwm(0.0, 0.0);
    fw.SetKeepAlive(true);
  };
  const client::StartResult started = fw.Start(start);
  if (!started.ok()) {
    if (started.armed) fw.Stop();
    if (started.failure == "no-link")
      throw std::runtime_error(
          fmt::format("{}: is ugv-firmware running, sending to {} (--udp-local) and listening "
                      "on {} (--udp-remote)?",
                      started.message, o.udp_local, o.udp_remote));
    throw std::runtime_error(started.failure + ": " + started.message);
  }

  FirmwareRecording out;
  // Why the recording cannot go on, or "".
  auto problem = [&](const client::Telemetry& t) -> std::string {
    if (fw.stop_requested()) return "interrupted";
    if (t.SecondsSinceMessage() > o.telemetry_timeout_s)
      return fmt::format("link lost: no telemetry for {:.1f} s", t.SecondsSinceMessage());
    if (!t.armed || !t.InMode(mav::SystemMode::kRunAuto))
      return fmt::format("the firmware left SYS_RUN_AUTO (now {}{}){}", t.ModeName(),
                         t.armed ? "" : ", disarmed",
                         t.statustext.empty() ? "" : ": " + t.statustext);
    return "";
  };
  for (const PlannedExperiment& e : plan) {
    bool stop = false;
    for (int attempt = 1;; ++attempt) {
      SlotTiming timing;
      std::optional<FirmwareExperiment> x = RecordOne(fw, e, ts, o, problem, out, timing);
      if (!x) {
        stop = true;
        break;
      }
      const int allowed =
          static_cast<int>(o.max_late_fraction * static_cast<double>(e.pwm_us.size()));
      // A person's drive is not repeated: it would be another drive.
      if (timing.late > allowed && attempt < o.max_attempts && e.kind != "gamepad") {
        fmt::print(stderr,
                   "ugv record: {}: {} of {} slots late (worst {:.0f} ms after the slot's start): "
                   "the host "
                   "fell behind the firmware's clock; recording it again ({} of {})\n",
                   e.name, timing.late, e.pwm_us.size(), 1e3 * timing.worst_s, attempt + 1,
                   o.max_attempts);
        ++out.repeated;
        continue;
      }
      if (timing.late > allowed)
        fmt::print(stderr,
                   "ugv record: warning: {}: {} of {} slots late (worst {:.0f} ms), kept after {} "
                   "attempts\n",
                   e.name, timing.late, e.pwm_us.size(), 1e3 * timing.worst_s, attempt);
      out.late_slots += timing.late;
      out.max_slot_delay_s = std::max(out.max_slot_delay_s, timing.worst_s);
      fmt::print(stderr, "ugv record: {} done ({} samples)\n", e.name, x->time_s.size());
      out.experiments.push_back(std::move(*x));
      break;
    }
    if (stop) break;
  }
  out.complete = out.experiments.size() == plan.size();
  const client::StopResult stopped = fw.Stop();
  if (!stopped.ok)
    fmt::print(stderr,
               "ugv record: warning: the firmware did not confirm SYS_SAFE and disarmed ({}; {})\n",
               stopped.safe.reason, stopped.disarm.reason);
  return out;
}

}  // namespace ugv::cli
