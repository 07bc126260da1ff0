#pragma once
// Locks and wake-ups of the firmware core, for both targets (docs/firmware.md,
// "Tasks"). The host runs the tasks on threads: the standard mutexes and a
// condition variable. The microcontroller build (UGV_BARE_METAL) runs the
// real-time tasks (sensing, actuation) from the SysTick interrupt, preempting the
// others, which run to completion from the scheduler's loop (mcu/common/scheduler.h).
// On its one core a lock is therefore a critical section: it masks interrupts
// (nested, counted) for the few instructions it is held, which excludes every
// other task; the board's runtime provides it (ugv_critical_enter/exit). A Signal
// is a flag the scheduler may poll.

#include <atomic>
#include <cstdint>

#if !defined(UGV_BARE_METAL)
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <shared_mutex>
#endif

namespace ugv::firmware {

#if defined(UGV_BARE_METAL)

}  // namespace ugv::firmware
extern "C" {
/// Masks interrupts (the first of nested calls saves the mask); from the runtime.
void ugv_critical_enter();
/// Restores the mask when the outermost critical section ends.
void ugv_critical_exit();
}
namespace ugv::firmware {

class Mutex {
 public:
  void lock() { ugv_critical_enter(); }
  void unlock() { ugv_critical_exit(); }
  bool try_lock() {
    lock();
    return true;
  }
};
class SharedMutex : public Mutex {
 public:
  void lock_shared() { lock(); }
  void unlock_shared() { unlock(); }
};
/// A pending wake-up: Notify sets it, Take clears and returns it.
class Signal {
 public:
  void Notify() { pending_.store(true, std::memory_order_release); }
  bool Take() { return pending_.exchange(false, std::memory_order_acq_rel); }

 private:
  std::atomic<bool> pending_{false};
};

#else

using Mutex = std::mutex;
using SharedMutex = std::shared_mutex;
/// A pending wake-up: Notify sets it and wakes a waiter; WaitFor returns at once
/// when one is pending (so a Notify between a check and the wait is never lost).
class Signal {
 public:
  void Notify() {
    {
      std::lock_guard lock(mutex_);
      pending_ = true;
    }
    cv_.notify_all();
  }
  bool Take() {
    std::lock_guard lock(mutex_);
    const bool p = pending_;
    pending_ = false;
    return p;
  }
  /// Waits until notified or timeout_us passed; clears the wake-up.
  void WaitFor(std::int64_t timeout_us) {
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, std::chrono::microseconds(timeout_us > 0 ? timeout_us : 0),
                 [this] { return pending_; });
    pending_ = false;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool pending_ = false;
};

#endif

}  // namespace ugv::firmware
