#include "mcu_hal.h"

#include <fmt/format.h>

#include <cstdio>
#include <new>

#include "board.h"
#include "cortex_m.h"
#include "runtime.h"

namespace ugv::mcu {

namespace {
constexpr std::uint64_t kUnixOriginUs = 1704067200ull * 1000000ull;  // 2024-01-01 00:00:00 UTC
}  // namespace

std::int64_t McuClock::MonotonicUs() { return mcu::MonotonicUs(); }
std::uint64_t McuClock::UnixUs() {
  return kUnixOriginUs + static_cast<std::uint64_t>(mcu::MonotonicUs());
}
void McuClock::SleepUntilUs(std::int64_t t) {
  while (mcu::MonotonicUs() < t) cm::WaitForInterrupt();
}

std::vector<firmware::ThreadStat> McuPlatform::Threads() {
  std::vector<firmware::ThreadStat> out;
  const double hz = static_cast<double>(BoardCoreClockHz());
  for (int i = 0; i < scheduler_.count(); ++i) {
    out.push_back(
        {scheduler_.name(i), i, static_cast<double>(scheduler_.stats(i).total_ticks) / hz});
  }
  return out;
}

std::string McuPlatform::HardwareInfo() {
  return fmt::format("{}\ncore clock {} MHz\nheap {} bytes in use, {} allocations after start-up\n",
                     BoardDescription(), BoardCoreClockHz() / 1000000, Heap().in_use_bytes,
                     Heap().allocations);
}

std::uint64_t McuPlatform::ResidentBytes() {
  return static_cast<std::uint64_t>(&__heap_start - &__data_start) + Heap().in_use_bytes;
}

void PrintTaskStats(const Scheduler& s) {
  char line[160];
  auto put = [&line](const fmt::format_to_n_result<char*>& r) {
    BoardConsoleWrite(line, r.size < sizeof(line) ? r.size : sizeof(line));
  };
  put(fmt::format_to_n(line, sizeof(line), "task-stats core_clock_hz {} uptime_us {}\n",
                       BoardCoreClockHz(), mcu::MonotonicUs()));
  for (int i = 0; i < s.count(); ++i) {
    const TaskStats t = s.stats(i);
    put(fmt::format_to_n(line, sizeof(line),
                         "task {} {} period_us {} runs {} mean_ticks {} max_ticks {} max_late_us "
                         "{} late_runs {} max_stack_bytes {} allocations {}\n",
                         s.name(i), s.foreground(i) ? "foreground" : "background", s.period_us(i),
                         t.runs, t.runs > 0 ? t.total_ticks / t.runs : 0, t.max_ticks,
                         t.max_late_us, t.late_runs, t.max_stack_bytes,
                         AllocationsAfterStartup(i)));
  }
}

void ReportTaskStats(void* scheduler, std::int64_t) {
  PrintTaskStats(*static_cast<const Scheduler*>(scheduler));
}

namespace {

alignas(firmware::Firmware) unsigned char g_firmware_storage[sizeof(firmware::Firmware)];
firmware::Firmware* g_fw = nullptr;

template <void (firmware::Firmware::*Step)(std::int64_t)>
void Periodic(void* fw, std::int64_t now) {
  (static_cast<firmware::Firmware*>(fw)->*Step)(now);
}
void Receive(void* fw, std::int64_t) { static_cast<firmware::Firmware*>(fw)->ReceiveStep(0); }
void Send(void* fw, std::int64_t now) { static_cast<firmware::Firmware*>(fw)->SendStep(now); }
void Logger(void* fw, std::int64_t) { static_cast<firmware::Firmware*>(fw)->LoggerStep(); }

}  // namespace

void RunFirmwareImage(const firmware::Hal& hal, const firmware::FirmwareOptions& options,
                      Scheduler& scheduler, const ExtraTask* extra, int n_extra) {
  for (;;) {
    g_fw = new (g_firmware_storage) firmware::Firmware(hal, options);
    firmware::Firmware& fw = *g_fw;
    const bool logging = fw.Start();
    const auto spec = fw.tasks();
    scheduler.Clear();
    for (int i = 0; i < n_extra; ++i) {
      scheduler.Add(extra[i].name, extra[i].period_us, extra[i].priority, extra[i].step,
                    extra[i].context);
    }
    // Priorities: the real-time pair in the foreground (the SysTick handler; sensing
    // before actuation within a period), then in the background the link,
    // telemetry, supervision, logging (scheduler.h).
    scheduler.Add(spec[firmware::kTaskSensing].name, spec[firmware::kTaskSensing].period_us, 80,
                  &Periodic<&firmware::Firmware::SensingStep>, &fw);
    scheduler.Add(spec[firmware::kTaskActuation].name, spec[firmware::kTaskActuation].period_us, 79,
                  &Periodic<&firmware::Firmware::ActuationStep>, &fw);
    scheduler.Add(spec[firmware::kTaskReceive].name, 1000, 40, &Receive, &fw);
    // net_tx polls the outbox every 2 ms; telemetry goes out at its own period inside.
    scheduler.Add(spec[firmware::kTaskSend].name, 2000, 30, &Send, &fw);
    scheduler.Add(spec[firmware::kTaskSupervise].name, spec[firmware::kTaskSupervise].period_us, 20,
                  &Periodic<&firmware::Firmware::SuperviseStep>, &fw);
    if (logging)
      scheduler.Add(spec[firmware::kTaskLogger].name, spec[firmware::kTaskLogger].period_us, 10,
                    &Logger, &fw);
    MarkStartupDone();
    // The scheduler stops when the core requests a stop (a reboot command).
    scheduler.Run([](void* f) { return static_cast<firmware::Firmware*>(f)->stop_requested(); },
                  &fw);
    fw.Finish();
    std::printf("ugv-firmware: software reset\n");
    fw.~Firmware();
  }
}

}  // namespace ugv::mcu

namespace ugv::firmware {
// On the microcontroller the core is never destroyed while tasks run: the
// scheduler has stopped (RunFirmwareImage) before a reset destroys it.
Firmware::~Firmware() { RequestStop(StopReason::kExternal); }
}  // namespace ugv::firmware
