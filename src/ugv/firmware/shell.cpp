#include "ugv/firmware/shell.h"

#include <fmt/format.h>

#include <cmath>
#include <map>

#include "ugv/firmware/firmware.h"

namespace ugv::firmware {

namespace {
constexpr const char* kPrompt = "ugv@firmware >> ";

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}
}  // namespace

std::string Shell::Help() {
  return "##### COMMAND LIST #####\n"
         "  top          CPU usage per thread, every second until a key\n"
         "  info         hardware, OS, memory, link and logger status\n"
         "  thread       active threads\n"
         "  clear        clear the screen\n"
         "  help         this list\n"
         "  display      sensor values once\n"
         "  display_r    sensor values every 0.2 s until a key\n"
         "  arm          try arming (reports the reason of a refusal)\n"
         "  disarm       disarm\n"
         "  calibration  magnetometer calibration (rotates in place)\n"
         "  ls           list the storage\n"
         "  cat <file>   show a file of the storage\n"
         "  reset        software restart\n"
         "  auto         go to SYS_RUN_AUTO\n"
         "  manual       go to SYS_RUN_MANUAL\n"
         "  safe         go to SYS_SAFE (disarms)\n"
         "########################\n";
}

std::string Shell::Display() const {
  const SensorData s = fw_.sensors();
  const ActuationData a = fw_.actuation();
  const SystemFlags f = fw_.flags();
  std::string out = fmt::format(
      "state {}  armed {}  t {:.2f} s\n"
      "encoders  L {:8d} counts {:7.3f} rad/s   R {:8d} counts {:7.3f} rad/s  [{}]\n"
      "gyro      {:8.4f} {:8.4f} {:8.4f} rad/s  [{}]\n"
      "accel     {:8.4f} {:8.4f} {:8.4f} m/s2\n"
      "mag       {:8.3f} {:8.3f} {:8.3f} uT  [{}]  heading {} ({})\n"
      "pwm       L {:8.1f} us  R {:8.1f} us\n",
      ToString(fw_.state()), f.armed ? "yes" : "no", static_cast<double>(s.time_us) * 1e-6,
      s.encoders.left_counts, s.encoders.left_rad_s, s.encoders.right_counts,
      s.encoders.right_rad_s, s.encoders_ok ? "online" : "OFFLINE", s.imu.gyro_rad_s[0],
      s.imu.gyro_rad_s[1], s.imu.gyro_rad_s[2], s.imu_ok ? "online" : "OFFLINE",
      s.imu.accel_m_s2[0], s.imu.accel_m_s2[1], s.imu.accel_m_s2[2], s.mag.field_ut[0],
      s.mag.field_ut[1], s.mag.field_ut[2], s.mag_ok ? "online" : "OFFLINE",
      std::isfinite(s.mag_heading_rad) ? fmt::format("{:.4f} rad", s.mag_heading_rad)
                                       : std::string("-"),
      s.mag_calibrated ? "calibrated" : "UNCALIBRATED", a.pwm_left_us, a.pwm_right_us);
  if (s.truth_valid) {
    out += fmt::format("truth     x {:.3f} m  y {:.3f} m  psi {:.4f} rad  v {:.3f} m/s\n",
                       s.truth.x_m, s.truth.y_m, s.truth.psi_rad, s.truth.v_m_s);
  }
  return out;
}

std::string Shell::StorageStatus() const {
  if (!fw_.options().storage_enabled) return "storage off (disabled at start: --no-storage)";
  if (!fw_.flags().storage_mounted) return fw_.storage_problem();
  return "storage mounted";
}

std::string Shell::Top() const {
  // CPU share per thread over the last second, from consecutive samples.
  static thread_local std::map<long, double> last_cpu;
  static thread_local double last_t = 0.0;
  const double t = static_cast<double>(fw_.uptime_us()) * 1e-6;
  const double dt = last_t > 0.0 ? t - last_t : 0.0;
  std::string out = fmt::format("{:<16} {:>8} {:>10} {:>8}\n", "thread", "tid", "cpu_s", "cpu_%");
  std::map<long, double> now_cpu;
  for (const ThreadStat& th : fw_.hal().platform->Threads()) {
    const auto it = last_cpu.find(th.tid);
    const double pct =
        (dt > 0.0 && it != last_cpu.end()) ? 100.0 * (th.cpu_s - it->second) / dt : 0.0;
    out += fmt::format("{:<16} {:>8} {:>10.3f} {:>8.1f}\n", th.name, th.tid, th.cpu_s, pct);
    now_cpu[th.tid] = th.cpu_s;
  }
  last_cpu = std::move(now_cpu);
  last_t = t;
  return out;
}

void Shell::RunSession(ShellIo& io, const std::atomic<bool>& stop) {
  io.Write("ugv-firmware shell: type `help`\n");
  io.Write(kPrompt);
  std::string line;
  while (!stop.load()) {
    const ShellIo::ReadStatus st = io.ReadLine(&line, 100);
    if (st == ShellIo::ReadStatus::kClosed) return;
    if (st == ShellIo::ReadStatus::kTimeout) continue;
    if (st == ShellIo::ReadStatus::kTooLong) {
      io.Write(fmt::format("line too long (max {} bytes): ignored\n", kMaxShellLineBytes));
    } else {
      Execute(line, io, stop);
    }
    if (stop.load()) return;
    io.Write(kPrompt);
  }
}

std::string Shell::Info() const {
  const JitterStats j = fw_.sensing_jitter();
  const auto ls = fw_.link_stats();
  const auto ps = fw_.parser_stats();
  const SystemFlags f = fw_.flags();
  return fw_.hal().platform->HardwareInfo() +
         fmt::format(
             "resident memory: {:.1f} MiB\nuptime: {:.1f} s\nsensing scheduling: {}\nsensing "
             "jitter: "
             "p50 {:.0f} us, p99 {:.0f} us, "
             "max {:.0f} us over {} periods\nlink: {} accepted, {} unsigned dropped, {} bad "
             "signature, "
             "{} "
             "replayed, {} stale; parser {} bad checksum, {} bytes skipped\n{}, logger {} "
             "({} records dropped)\ncalibration: {}\nshell sessions: {} open (limit {})\n",
             static_cast<double>(fw_.hal().platform->ResidentBytes()) / (1024.0 * 1024.0),
             static_cast<double>(fw_.uptime_us()) * 1e-6,
             fw_.realtime_sensing() ? "SCHED_FIFO 80" : "normal (real-time refused)", j.p50_us,
             j.p99_us, j.max_us, j.samples, ls.accepted, ls.dropped_unsigned,
             ls.dropped_bad_signature, ls.dropped_replayed, ls.dropped_stale, ps.bad_checksum,
             ps.skipped_bytes, StorageStatus(), f.logger_running ? "running" : "off",
             fw_.logger_dropped(), fw_.last_calibration_message(), fw_.shell_sessions(),
             kMaxShellSessions);
}

void Shell::Execute(std::string_view raw, ShellIo& io, const std::atomic<bool>& stop) {
  const std::string_view line = Trim(raw);
  if (line.empty()) return;
  const std::size_t sp = line.find(' ');
  const std::string_view cmd = line.substr(0, sp);
  const std::string_view arg =
      sp == std::string_view::npos ? std::string_view{} : Trim(line.substr(sp + 1));
  Storage& storage = *fw_.hal().storage;

  if (cmd == "help") {
    io.Write(Help());
  } else if (cmd == "clear") {
    io.Write("\x1b[2J\x1b[H");
  } else if (cmd == "display") {
    io.Write(Display());
  } else if (cmd == "display_r" || cmd == "top") {
    const bool is_top = cmd == "top";
    io.Write(is_top ? "(press Enter to stop)\n" : "(press Enter to stop)\n");
    do {
      io.Write(is_top ? Top() : Display());
      io.Write("--\n");
    } while (!stop.load() && !io.KeyPressed(is_top ? 1000 : 200));
  } else if (cmd == "info") {
    io.Write(Info());
  } else if (cmd == "thread") {
    for (const ThreadStat& th : fw_.hal().platform->Threads()) {
      io.Write(fmt::format("{:<16} tid {}\n", th.name, th.tid));
    }
  } else if (cmd == "arm") {
    const ArmResult r = fw_.Arm();
    io.Write(r.ok ? "armed\n" : fmt::format("arming refused: {}\n", r.reason));
  } else if (cmd == "disarm") {
    fw_.Disarm();
    io.Write("disarmed\n");
  } else if (cmd == "auto" || cmd == "manual" || cmd == "safe") {
    const FsmEvent e = cmd == "auto"     ? FsmEvent::kSelectAuto
                       : cmd == "manual" ? FsmEvent::kSelectManual
                                         : FsmEvent::kSelectSafe;
    Reason why;
    if (fw_.Request(e, &why)) {
      io.Write(fmt::format("state {}\n", ToString(fw_.state())));
    } else {
      io.Write(fmt::format("refused: {}\n", why.view()));
    }
  } else if (cmd == "calibration") {
    Reason why;
    if (!fw_.StartCalibration(&why)) {
      io.Write(fmt::format("calibration refused: {}\n", why.view()));
      return;
    }
    io.Write("rotating in place...\n");
    // The calibration is not interruptible by a key: it ends itself. A terminal
    // that closes meanwhile ends the wait (the session ends, the calibration goes on).
    while (!stop.load() && fw_.state() == FsmState::kCalibrating && !io.closed())
      io.KeyPressed(500);
    if (io.closed()) return;
    io.Write(fw_.last_calibration_message() + "\n");
  } else if (cmd == "ls" || cmd == "cat") {
    if (!fw_.flags().storage_mounted) {
      io.Write(fmt::format("{}: {}\n", cmd, StorageStatus()));
      return;
    }
    if (cmd == "ls") {
      for (const FileInfo& f : storage.List())
        io.Write(fmt::format("{:>10}  {}\n", f.size_bytes, f.name));
      return;
    }
    if (arg.empty()) {
      io.Write("usage: cat <file>\n");
      return;
    }
    std::string content, why;
    if (!storage.ReadFile(arg, &content, &why)) {
      io.Write(fmt::format("cat: {}: {}\n", arg, why.empty() ? "cannot read the file" : why));
      return;
    }
    io.Write(content);
    if (!content.empty() && content.back() != '\n') io.Write("\n");
  } else if (cmd == "reset") {
    io.Write("software reset\n");
    fw_.RequestStop(StopReason::kReset);
  } else {
    io.Write(fmt::format("unknown command '{}': type `help`\n", cmd));
  }
}

}  // namespace ugv::firmware
