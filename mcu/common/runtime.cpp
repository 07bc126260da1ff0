#include "runtime.h"

#include <reent.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "board.h"
#include "cortex_m.h"

namespace ugv::mcu {

namespace {
volatile std::uint32_t g_ms = 0;
std::uint32_t g_reload = 0;
bool g_startup_done = false;
int g_heap_task = -1;
constexpr int kMaxTasks = 16;
std::uint32_t g_allocs[kMaxTasks + 1] = {};  // [kMaxTasks]: outside any task
char* g_brk = nullptr;
void (*volatile g_tick_hook)(void*) = nullptr;
void* volatile g_tick_context = nullptr;
std::uint32_t g_critical_depth = 0;
std::uint32_t g_critical_primask = 0;
}  // namespace

void StartTimeBase() {
  // Exception priorities: the UART interrupts 0 (highest), SysTick 0x80, PendSV
  // 0xFF (lowest), which runs the real-time tasks (scheduler.h). SysTick preempts
  // them, so the time base keeps counting during a long foreground step.
  cm::Reg(cm::kScbShpr3) = (cm::Reg(cm::kScbShpr3) & 0x0000FFFFu) | 0x80000000u | 0x00FF0000u;
  g_reload = BoardCoreClockHz() / 1000 - 1;
  cm::Reg(cm::kSysTickRvr) = g_reload;
  cm::Reg(cm::kSysTickCvr) = 0;
  cm::Reg(cm::kSysTickCsr) = 0x7;  // processor clock, interrupt, enable
}

std::uint64_t CoreTicks() {
  for (;;) {
    const std::uint32_t ms = g_ms;
    const std::uint32_t val = cm::Reg(cm::kSysTickCvr);
    const bool pending = (cm::Reg(cm::kScbIcsr) & (1u << 26)) != 0;
    if (ms != g_ms) continue;  // the interrupt ran in between: read again
    // A wrap whose interrupt has not run yet (interrupts masked) counts too.
    const std::uint64_t wraps = ms + (pending && val > g_reload / 2 ? 1u : 0u);
    return wraps * (std::uint64_t{g_reload} + 1) + (g_reload - val);
  }
}

std::int64_t MonotonicUs() {
  return static_cast<std::int64_t>(CoreTicks() * 1000000ull / BoardCoreClockHz());
}

void MarkStartupDone() { g_startup_done = true; }
void SetHeapTask(int task) { g_heap_task = task; }
int HeapTask() { return g_heap_task; }

void SetTickHook(void (*hook)(void*), void* context) {
  const std::uint32_t primask = cm::DisableInterrupts();
  g_tick_hook = hook;
  g_tick_context = context;
  cm::RestoreInterrupts(primask);
}
std::uint32_t AllocationsAfterStartup(int task) {
  return task >= 0 && task < kMaxTasks ? g_allocs[task] : g_allocs[kMaxTasks];
}
HeapStats Heap() {
  HeapStats h;
  std::uint32_t total = 0;
  for (std::uint32_t a : g_allocs) total += a;
  h.allocations = total;
  h.in_use_bytes = g_brk ? static_cast<std::uint32_t>(g_brk - &__heap_start) : 0;
  return h;
}

}  // namespace ugv::mcu

extern "C" {
using namespace ugv::mcu;

void SysTick_Handler() {
  g_ms = g_ms + 1;
  if (g_tick_hook != nullptr) cm::Reg(cm::kScbIcsr) = 1u << 28;  // PENDSVSET
}
// The tick hook at the lowest priority, after SysTick and any interrupt it preempted.
void PendSV_Handler() {
  if (auto* hook = g_tick_hook) hook(g_tick_context);
}

// Critical sections (ugv/firmware/sync.h): one core, so masking interrupts excludes
// every other task. Nested sections count; the outermost restores the mask it found.
void ugv_critical_enter() {
  const std::uint32_t primask = cm::DisableInterrupts();
  if (g_critical_depth++ == 0) g_critical_primask = primask;
}
void ugv_critical_exit() {
  if (--g_critical_depth == 0) cm::RestoreInterrupts(g_critical_primask);
}
// newlib's malloc calls these around its free lists: an allocation in the SysTick
// handler's tasks must not interleave with one in the loop's.
void __malloc_lock(struct _reent*) { ugv_critical_enter(); }
void __malloc_unlock(struct _reent*) { ugv_critical_exit(); }

// --- Heap: between the end of .bss and the stack's reserved area (linker script). ---
void* _sbrk(std::ptrdiff_t increment) {
  if (g_brk == nullptr) g_brk = &__heap_start;
  if (g_brk + increment > &__heap_end) {
    errno = ENOMEM;
    return reinterpret_cast<void*>(-1);
  }
  char* old = g_brk;
  g_brk += increment;
  return old;
}
// Linked with --wrap=malloc: every allocation after start-up is counted.
void* __real_malloc(std::size_t n);
void* __wrap_malloc(std::size_t n) {
  if (g_startup_done) {
    ++g_allocs[g_heap_task >= 0 && g_heap_task < kMaxTasks ? g_heap_task : kMaxTasks];
  }
  return __real_malloc(n);
}

// --- newlib system calls. ---
int _write(int fd, const char* buf, int len) {
  if (fd != 1 && fd != 2) {
    errno = EBADF;
    return -1;
  }
  BoardConsoleWrite(buf, static_cast<std::size_t>(len));
  return len;
}
int _read(int, char*, int) { return 0; }
int _close(int) { return -1; }
int _lseek(int, int, int) { return 0; }
int _fstat(int, struct stat* st) {
  st->st_mode = S_IFCHR;
  return 0;
}
int _isatty(int) { return 1; }
int _getpid() { return 1; }
int _kill(int, int) {
  errno = EINVAL;
  return -1;
}
[[noreturn]] void _exit(int code) { BoardExit(code); }

// --- 64-bit atomics: ARMv7-M has no LDREXD/STREXD; a short critical section
// (interrupts masked) is what libatomic does on a single core. ---
#define UGV_ATOMIC8_BEGIN const std::uint32_t primask = cm::DisableInterrupts()
#define UGV_ATOMIC8_END cm::RestoreInterrupts(primask)
std::uint64_t __atomic_load_8(const volatile void* p, int) {
  UGV_ATOMIC8_BEGIN;
  const std::uint64_t v = *static_cast<const volatile std::uint64_t*>(p);
  UGV_ATOMIC8_END;
  return v;
}
void __atomic_store_8(volatile void* p, std::uint64_t v, int) {
  UGV_ATOMIC8_BEGIN;
  *static_cast<volatile std::uint64_t*>(p) = v;
  UGV_ATOMIC8_END;
}
std::uint64_t __atomic_exchange_8(volatile void* p, std::uint64_t v, int) {
  UGV_ATOMIC8_BEGIN;
  const std::uint64_t old = *static_cast<volatile std::uint64_t*>(p);
  *static_cast<volatile std::uint64_t*>(p) = v;
  UGV_ATOMIC8_END;
  return old;
}
bool __atomic_compare_exchange_8(volatile void* p, void* expected, std::uint64_t desired, bool, int,
                                 int) {
  UGV_ATOMIC8_BEGIN;
  auto* q = static_cast<volatile std::uint64_t*>(p);
  auto* e = static_cast<std::uint64_t*>(expected);
  const bool ok = *q == *e;
  if (ok)
    *q = desired;
  else
    *e = *q;
  UGV_ATOMIC8_END;
  return ok;
}
std::uint64_t __atomic_fetch_add_8(volatile void* p, std::uint64_t v, int) {
  UGV_ATOMIC8_BEGIN;
  const std::uint64_t old = *static_cast<volatile std::uint64_t*>(p);
  *static_cast<volatile std::uint64_t*>(p) = old + v;
  UGV_ATOMIC8_END;
  return old;
}
std::uint64_t __atomic_fetch_sub_8(volatile void* p, std::uint64_t v, int) {
  UGV_ATOMIC8_BEGIN;
  const std::uint64_t old = *static_cast<volatile std::uint64_t*>(p);
  *static_cast<volatile std::uint64_t*>(p) = old - v;
  UGV_ATOMIC8_END;
  return old;
}
}
