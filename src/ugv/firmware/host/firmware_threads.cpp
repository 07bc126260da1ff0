// The host runner of the firmware core: each task of Firmware::tasks() on a
// thread of its own, plus the shell threads (docs/firmware.md, "Tasks").
// The microcontroller runs the same steps on its scheduler (mcu/common/).

#include <fmt/format.h>

#include <algorithm>
#include <memory>
#include <thread>

#include "ugv/firmware/firmware.h"
#include "ugv/firmware/shell.h"

namespace ugv::firmware {

Firmware::~Firmware() {
  RequestStop(StopReason::kExternal);
  StopThreads();
}

template <class Step>
void Firmware::StartThread(const char* name, Step step) {
  threads_.emplace_back([this, name, step] {
    hal_.platform->RegisterThread(name);
    step();
    hal_.platform->UnregisterThread();
  });
}

void Firmware::StopThreads() {
  stop_.store(true);
  outbox_.Wake();
  for (auto& t : threads_) {
    if (t.joinable()) t.join();
  }
  threads_.clear();
}

StopReason Firmware::Run() {
  const bool logging = Start();
  const std::array<TaskSpec, kTaskCount> spec = tasks();
  // A periodic task: absolute deadlines; after an overrun of more than ten
  // periods it does not try to catch up in a burst.
  auto periodic = [this](const TaskSpec& t, auto step) {
    return [this, t, step] {
      if (t.priority > 0) {
        const bool rt = hal_.platform->RequestRealtime(t.priority);
        if (std::string_view(t.name) == "sensing") realtime_sensing_.store(rt);
      }
      std::int64_t next = hal_.clock->MonotonicUs();
      while (!stop_.load(std::memory_order_relaxed)) {
        next += t.period_us;
        hal_.clock->SleepUntilUs(next);
        const std::int64_t now = hal_.clock->MonotonicUs();
        if (now - next > 10 * t.period_us) next = now;
        step(now);
      }
    };
  };
  StartThread(spec[kTaskActuation].name,
              periodic(spec[kTaskActuation], [this](std::int64_t now) { ActuationStep(now); }));
  StartThread(spec[kTaskSensing].name,
              periodic(spec[kTaskSensing], [this](std::int64_t now) { SensingStep(now); }));
  StartThread(spec[kTaskReceive].name, [this] {
    while (!stop_.load()) ReceiveStep(50);
  });
  StartThread(spec[kTaskSend].name, [this] {
    while (!stop_.load()) {
      const std::int64_t next = SendStep(hal_.clock->MonotonicUs());
      outbox_.WaitFor(hal_.clock->RealDurationUs(next - hal_.clock->MonotonicUs()));
    }
  });
  if (logging) {
    StartThread(spec[kTaskLogger].name, [this, period = spec[kTaskLogger].period_us] {
      while (!stop_.load()) {
        LoggerStep();
        hal_.clock->SleepUntilUs(hal_.clock->MonotonicUs() + period);
      }
    });
  }
  if (hal_.terminal) StartThread("shell", [this] { TerminalLoop(); });
  if (hal_.shell_server) StartThread("shell_tcp", [this] { ShellServerLoop(); });

  // The caller's thread supervises.
  while (!stop_.load()) {
    const std::int64_t now = hal_.clock->MonotonicUs();
    SuperviseStep(now);
    if (stop_.load()) break;
    hal_.clock->SleepUntilUs(now + spec[kTaskSupervise].period_us);
  }
  StopThreads();
  return Finish();
}

// --- Shell threads. ---

void Firmware::TerminalLoop() {
  Shell shell(*this);
  shell.RunSession(*hal_.terminal, stop_);
}

void Firmware::ShellServerLoop() {
  // Each session runs in its own thread; a finished one (the client closed) is
  // joined and its slot reused before the next client is admitted.
  struct Session {
    std::thread thread;
    std::shared_ptr<std::atomic<bool>> done;
  };
  std::vector<Session> sessions;
  auto reap = [&] {
    for (auto it = sessions.begin(); it != sessions.end();) {
      if (it->done->load()) {
        it->thread.join();
        it = sessions.erase(it);
      } else {
        ++it;
      }
    }
    shell_sessions_.store(static_cast<int>(sessions.size()));
  };
  while (!stop_.load()) {
    std::unique_ptr<ShellIo> io = hal_.shell_server->Accept(100);
    reap();
    if (!io) continue;
    if (sessions.size() >= static_cast<std::size_t>(kMaxShellSessions)) {
      io->Write(
          fmt::format("too many shell sessions: {} are open, the limit; close one and retry\n",
                      kMaxShellSessions));
      continue;  // closes the connection
    }
    auto done = std::make_shared<std::atomic<bool>>(false);
    std::shared_ptr<ShellIo> shared(std::move(io));
    sessions.push_back({std::thread([this, shared, done] {
                          hal_.platform->RegisterThread("shell_session");
                          Shell shell(*this);
                          shell.RunSession(*shared, stop_);
                          hal_.platform->UnregisterThread();
                          done->store(true);
                        }),
                        done});
    shell_sessions_.store(static_cast<int>(sessions.size()));
  }
  for (auto& s : sessions) s.thread.join();
  shell_sessions_.store(0);
}

}  // namespace ugv::firmware
