#include "scheduler.h"

#include "cortex_m.h"
#include "runtime.h"

namespace ugv::mcu {

int Scheduler::Add(const char* name, std::int64_t period_us, int priority, Step step,
                   void* context) {
  if (count_ == kMaxTasks) return -1;
  Task& t = tasks_[static_cast<std::size_t>(count_)];
  t = Task{};
  t.name = name;
  t.period_us = period_us > 0 ? period_us : 1000;
  t.priority = priority;
  t.step = step;
  t.context = context;
  // Due on a millisecond tick, when the foreground is dispatched.
  t.next_us = MonotonicUs() / 1000 * 1000 + t.period_us;
  return count_++;
}

TaskStats Scheduler::stats(int i) const {
  const std::uint32_t primask = cm::DisableInterrupts();
  const TaskStats s = tasks_[static_cast<std::size_t>(i)].stats;
  cm::RestoreInterrupts(primask);
  return s;
}

int Scheduler::Ready(bool fg, std::int64_t now) const {
  int ready = -1;
  for (int i = 0; i < count_; ++i) {
    const Task& t = tasks_[static_cast<std::size_t>(i)];
    if ((t.priority >= kForegroundPriority) != fg || t.next_us > now) continue;
    if (ready < 0 || t.priority > tasks_[static_cast<std::size_t>(ready)].priority) ready = i;
  }
  return ready;
}

namespace {
constexpr std::uint32_t kPaint = 0xC5AC5AC5u;
}  // namespace

void Scheduler::RunStep(int index, std::int64_t now) {
  Task& t = tasks_[static_cast<std::size_t>(index)];
  // Stack probe: paint the window below the current stack pointer (free stack).
  volatile std::uint32_t* sp0 = nullptr;
  volatile std::uint32_t* window = nullptr;
  if (probe_) {
    asm volatile("mov %0, sp" : "=r"(sp0));
    auto* const bottom = reinterpret_cast<volatile std::uint32_t*>(&__heap_end);
    window = sp0 - t.probe_words > bottom ? sp0 - t.probe_words : bottom;
    for (volatile std::uint32_t* p = window; p < sp0; ++p) *p = kPaint;
  }
  const std::int64_t late = now - t.next_us;
  t.next_us += t.period_us;
  if (now - t.next_us > 10 * t.period_us) t.next_us = now + t.period_us;
  const int heap_task = HeapTask();  // the background task this step preempted, if any
  SetHeapTask(index);
  const std::uint64_t t0 = CoreTicks();
  t.step(t.context, now);
  const std::uint64_t dt = CoreTicks() - t0;
  SetHeapTask(heap_task);
  std::uint32_t depth = 0;
  if (window != nullptr) {
    volatile std::uint32_t* p = window;
    while (p < sp0 && *p == kPaint) ++p;
    depth = static_cast<std::uint32_t>(sp0 - p) * 4;
    if (p == window && t.probe_words < 16384)
      t.probe_words *= 2;  // reached the end: look deeper next time
  }
  const std::uint32_t primask = cm::DisableInterrupts();
  if (depth > t.stats.max_stack_bytes) t.stats.max_stack_bytes = depth;
  t.stats.runs++;
  t.stats.total_ticks += dt;
  if (dt > t.stats.max_ticks) t.stats.max_ticks = static_cast<std::uint32_t>(dt);
  if (late > static_cast<std::int64_t>(t.stats.max_late_us))
    t.stats.max_late_us = static_cast<std::uint32_t>(late);
  if (late > 1000) t.stats.late_runs++;
  cm::RestoreInterrupts(primask);
}

void Scheduler::Foreground(void* scheduler) {
  auto& s = *static_cast<Scheduler*>(scheduler);
  for (;;) {
    const std::int64_t now = MonotonicUs();
    const int i = s.Ready(true, now);
    if (i < 0) return;
    s.RunStep(i, now);
  }
}

void Scheduler::Run(bool (*stop)(void*), void* context) {
  SetTickHook(&Foreground, this);
  while (!stop(context)) {
    const std::int64_t now = MonotonicUs();
    const int i = Ready(false, now);
    if (i < 0) {
      cm::WaitForInterrupt();  // the next SysTick (1 ms) or a UART interrupt
      continue;
    }
    RunStep(i, now);
  }
  SetTickHook(nullptr, nullptr);
}

}  // namespace ugv::mcu
