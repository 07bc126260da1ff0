#pragma once
// The board-independent part of the microcontroller HAL: clock on SysTick, the
// platform services of the shell (tasks instead of threads), and the image's
// main loop that runs the firmware core's tasks on the scheduler.

#include <atomic>
#include <cstdint>

#include "scheduler.h"
#include "ugv/firmware/firmware.h"
#include "ugv/firmware/hal.h"

namespace ugv::mcu {

class McuClock final : public firmware::Clock {
 public:
  std::int64_t MonotonicUs() override;
  /// No real-time clock: a fixed origin (2024-01-01) plus the time since boot,
  /// so signing timestamps increase (docs/firmware.md says what that implies).
  std::uint64_t UnixUs() override;
  void SleepUntilUs(std::int64_t monotonic_us) override;
};

class McuPlatform final : public firmware::Platform {
 public:
  explicit McuPlatform(const Scheduler& s) : scheduler_(s) {}
  void RegisterThread(std::string_view) override {}
  void UnregisterThread() override {}
  bool RequestRealtime(int) override { return true; }  ///< the scheduler's priorities are real time
  std::vector<firmware::ThreadStat> Threads() override;
  std::string HardwareInfo() override;
  std::uint64_t ResidentBytes() override;

 private:
  const Scheduler& scheduler_;
};

/// An extra task of the image (the simulated plant, a fault injector).
struct ExtraTask {
  const char* name;
  std::int64_t period_us;
  int priority;
  Scheduler::Step step;
  void* context;
};

/// Prints a header line and one line per task of the scheduler to the console: period,
/// runs, mean and longest step in ticks of the core clock (CoreTicks), heap allocations
/// after start-up (docs/firmware.md, "Footprint and timing"). Uses no heap.
void PrintTaskStats(const Scheduler& scheduler);
/// An ExtraTask step: PrintTaskStats(*static_cast<const Scheduler*>(scheduler)).
void ReportTaskStats(void* scheduler, std::int64_t now_us);

/// Runs the firmware core on the scheduler: Start, the tasks of
/// Firmware::tasks() (event-driven ones polled every millisecond), the extra
/// tasks, until a stop; a software reset starts a fresh core in the same
/// static storage, as a reboot would. Never returns.
[[noreturn]] void RunFirmwareImage(const firmware::Hal& hal,
                                   const firmware::FirmwareOptions& options, Scheduler& scheduler,
                                   const ExtraTask* extra, int n_extra);

}  // namespace ugv::mcu
