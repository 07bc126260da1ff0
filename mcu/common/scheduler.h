#pragma once
// A fixed-priority scheduler on the SysTick time base (docs/firmware.md, "Tasks"),
// in two levels, the classic foreground/background of a bare-metal controller:
//  - foreground: tasks of priority >= kForegroundPriority (sensing, actuation, and
//    the simulated plant of the emulated board) run from the PendSV handler that
//    each millisecond's SysTick pends, highest priority first, each to completion.
//    They preempt the background, so their latency is bounded by the longest
//    critical section (ugv/firmware/sync.h) and the longest foreground step, not by
//    the longest step of any task.
//  - background: the other tasks run from Run's loop, the ready one of highest
//    priority (ties: the one registered first) to completion, then the loop looks
//    again; with nothing ready it sleeps (WFI) until the next interrupt.
// Exception priorities: the UART interrupts 0 preempt everything, then SysTick
// (the time base keeps counting during a long foreground step), PendSV lowest. Deadlines are
// absolute (next += period); after an overrun of more than ten periods a task restarts from now
// instead of catching up. Per task it records the runs, the longest and total step time in core
// clock ticks (CoreTicks; a background step's time includes the foreground's preemptions), the
// largest lateness (start of the step after its due time) and its heap allocations after start-up.

#include <array>
#include <cstdint>

namespace ugv::mcu {

struct TaskStats {
  std::uint32_t runs = 0;
  std::uint64_t total_ticks = 0;
  std::uint32_t max_ticks = 0;
  std::uint32_t max_late_us = 0;  ///< largest delay of a step's start after it was due
  std::uint32_t late_runs = 0;    ///< steps that started more than 1 ms after they were due
  /// Deepest stack below the step's start (EnableStackProbe; 0 when off). A background
  /// step's figure includes the foreground and exception frames of a preemption in it.
  std::uint32_t max_stack_bytes = 0;
};

class Scheduler {
 public:
  using Step = void (*)(void* context, std::int64_t now_us);
  static constexpr int kMaxTasks = 12;
  static constexpr int kForegroundPriority = 50;
  /// Adds a task; returns its index.
  int Add(const char* name, std::int64_t period_us, int priority, Step step, void* context);
  /// Runs until stop(context) returns true (checked after every background step);
  /// the foreground runs from the SysTick handler meanwhile, and not after Run returns.
  void Run(bool (*stop)(void*), void* context);
  void Clear() { count_ = 0; }
  int count() const { return count_; }
  const char* name(int i) const { return tasks_[static_cast<std::size_t>(i)].name; }
  std::int64_t period_us(int i) const { return tasks_[static_cast<std::size_t>(i)].period_us; }
  bool foreground(int i) const {
    return tasks_[static_cast<std::size_t>(i)].priority >= kForegroundPriority;
  }
  /// A consistent copy (the foreground may be updating it).
  TaskStats stats(int i) const;
  /// Measures each step's stack depth: before the step the free stack below it is
  /// painted over a window (4 KB to start, doubled when a step reaches its end),
  /// after it the deepest overwritten word is found. For emulation and tests: it
  /// costs a write and a read per word of the window.
  void EnableStackProbe(bool on) { probe_ = on; }

 private:
  struct Task {
    const char* name = "";
    std::int64_t period_us = 0;
    int priority = 0;
    Step step = nullptr;
    void* context = nullptr;
    std::int64_t next_us = 0;
    std::uint32_t probe_words = 1024;
    TaskStats stats;
  };
  /// The due task of highest priority of the level, or -1.
  int Ready(bool foreground, std::int64_t now) const;
  void RunStep(int index, std::int64_t now);
  static void Foreground(void* scheduler);

  std::array<Task, kMaxTasks> tasks_{};
  int count_ = 0;
  bool probe_ = false;
};

}  // namespace ugv::mcu
