#pragma once
// The bare-metal runtime shared by the images: SysTick time base, heap
// accounting, and the newlib system calls (docs/firmware.md, "Microcontroller build").

#include <cstdint>

/// Linker script symbols (common/sections.ld).
extern "C" char __data_start, __heap_start, __heap_end;

namespace ugv::mcu {

/// Starts SysTick at 1 kHz on the core clock.
void StartTimeBase();
/// Monotonic time [µs] since StartTimeBase (SysTick milliseconds + the counter).
std::int64_t MonotonicUs();
/// SysTick counter ticks since start (core clock cycles in hardware; in QEMU
/// with -icount, instructions times the clock ratio): for timing steps.
std::uint64_t CoreTicks();

struct HeapStats {
  std::uint32_t allocations = 0;   ///< malloc calls since start-up ended
  std::uint32_t in_use_bytes = 0;  ///< sbrk high-water mark
};
/// Ends start-up: allocations from now on are counted, per task (SetHeapTask).
void MarkStartupDone();
/// The task the scheduler is running (-1: none); allocations are charged to it.
void SetHeapTask(int task);
int HeapTask();
/// Called after each millisecond tick (the scheduler's real-time tasks), from
/// PendSV, which SysTick pends and which has the lowest exception priority;
/// nullptr removes it.
void SetTickHook(void (*hook)(void* context), void* context);
std::uint32_t AllocationsAfterStartup(int task);
HeapStats Heap();

}  // namespace ugv::mcu
