#pragma once
// A fixed-priority, run-to-completion scheduler on the SysTick time base
// (docs/firmware.md, "Tasks"). Each task is a step function with a period; the
// loop runs the ready task of highest priority (ties: the one registered first)
// to completion, then looks again; with nothing ready it sleeps (WFI) until the
// next SysTick. A step is never preempted by another task, so the firmware's
// locks are empty (ugv/firmware/sync.h); only interrupt handlers (UART rings)
// run in between. Deadlines are absolute (next += period); after an overrun of
// more than ten periods a task restarts from now instead of catching up.
// Per task it records the runs and the longest and total step time in core
// clock ticks (CoreTicks), and its heap allocations after start-up.

#include <array>
#include <cstdint>

namespace ugv::mcu {

struct TaskStats {
  std::uint32_t runs = 0;
  std::uint64_t total_ticks = 0;
  std::uint32_t max_ticks = 0;
};

class Scheduler {
 public:
  using Step = void (*)(void* context, std::int64_t now_us);
  static constexpr int kMaxTasks = 12;
  /// Adds a task; returns its index.
  int Add(const char* name, std::int64_t period_us, int priority, Step step, void* context);
  /// Runs until stop(context) returns true (checked after every step).
  void Run(bool (*stop)(void*), void* context);
  void Clear() { count_ = 0; }
  int count() const { return count_; }
  const char* name(int i) const { return tasks_[static_cast<std::size_t>(i)].name; }
  std::int64_t period_us(int i) const { return tasks_[static_cast<std::size_t>(i)].period_us; }
  const TaskStats& stats(int i) const { return tasks_[static_cast<std::size_t>(i)].stats; }

 private:
  struct Task {
    const char* name = "";
    std::int64_t period_us = 0;
    int priority = 0;
    Step step = nullptr;
    void* context = nullptr;
    std::int64_t next_us = 0;
    TaskStats stats;
  };
  std::array<Task, kMaxTasks> tasks_{};
  int count_ = 0;
};

}  // namespace ugv::mcu
