#include "interrupt.h"

namespace ugv::cli {
namespace {

std::atomic<bool> g_requested{false};
std::atomic<int> g_signal{0};

extern "C" void OnInterruptSignal(int signo) {
  g_signal.store(signo);
  g_requested.store(true);
}

}  // namespace

InterruptScope::InterruptScope() {
  g_requested.store(false);
  g_signal.store(0);
  struct sigaction sa {};
  sa.sa_handler = OnInterruptSignal;
  sigemptyset(&sa.sa_mask);
  ::sigaction(SIGINT, &sa, &old_int_);
  ::sigaction(SIGTERM, &sa, &old_term_);
  ::sigaction(SIGHUP, &sa, &old_hup_);
}

InterruptScope::~InterruptScope() {
  ::sigaction(SIGINT, &old_int_, nullptr);
  ::sigaction(SIGTERM, &old_term_, nullptr);
  ::sigaction(SIGHUP, &old_hup_, nullptr);
}

const std::atomic<bool>* InterruptScope::flag() { return &g_requested; }
int InterruptScope::signal_number() { return g_signal.load(); }

}  // namespace ugv::cli
