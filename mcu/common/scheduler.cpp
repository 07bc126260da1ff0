#include "scheduler.h"

#include "cortex_m.h"
#include "runtime.h"

namespace ugv::mcu {

int Scheduler::Add(const char* name, std::int64_t period_us, int priority, Step step, void* context) {
  if (count_ == kMaxTasks) return -1;
  Task& t = tasks_[static_cast<std::size_t>(count_)];
  t = Task{};
  t.name = name;
  t.period_us = period_us > 0 ? period_us : 1000;
  t.priority = priority;
  t.step = step;
  t.context = context;
  t.next_us = MonotonicUs() + t.period_us;
  return count_++;
}

void Scheduler::Run(bool (*stop)(void*), void* context) {
  while (!stop(context)) {
    const std::int64_t now = MonotonicUs();
    Task* ready = nullptr;
    int ready_index = -1;
    for (int i = 0; i < count_; ++i) {
      Task& t = tasks_[static_cast<std::size_t>(i)];
      if (t.next_us <= now && (ready == nullptr || t.priority > ready->priority)) {
        ready = &t;
        ready_index = i;
      }
    }
    if (ready == nullptr) {
      cm::WaitForInterrupt();  // the next SysTick (1 ms) or a UART interrupt
      continue;
    }
    ready->next_us += ready->period_us;
    if (now - ready->next_us > 10 * ready->period_us) ready->next_us = now + ready->period_us;
    SetHeapTask(ready_index);
    const std::uint64_t t0 = CoreTicks();
    ready->step(ready->context, now);
    const std::uint64_t dt = CoreTicks() - t0;
    SetHeapTask(-1);
    ready->stats.runs++;
    ready->stats.total_ticks += dt;
    if (dt > ready->stats.max_ticks) ready->stats.max_ticks = static_cast<std::uint32_t>(dt);
  }
}

}  // namespace ugv::mcu
