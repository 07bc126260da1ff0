#pragma once
// Fakes of the HAL parts for the unit tests of the firmware's parts: a clock the
// test sets, a socket that records what is sent and hands out what the test queued,
// sensors that return what the test put in them.

#include <cstdint>
#include <deque>
#include <span>
#include <vector>

#include "ugv/firmware/hal.h"
#include "ugv/firmware/link_port.h"
#include "ugv/mavlink/messages.h"

namespace ugv::firmware::testing {

class FakeClock final : public Clock {
 public:
  std::int64_t MonotonicUs() override { return now_us; }
  std::uint64_t UnixUs() override {
    return 1704067200ull * 1000000ull + static_cast<std::uint64_t>(now_us);
  }
  void SleepUntilUs(std::int64_t t) override { now_us = t; }
  std::int64_t now_us = 1'000'000;
};

class FakeSocket final : public DatagramSocket {
 public:
  bool Send(std::span<const std::uint8_t> d) override {
    sent.emplace_back(d.begin(), d.end());
    return true;
  }
  long Receive(std::span<std::uint8_t> buffer, int) override {
    if (incoming.empty()) return 0;
    const std::vector<std::uint8_t> d = incoming.front();
    incoming.pop_front();
    std::copy(d.begin(), d.end(), buffer.begin());
    return static_cast<long>(d.size());
  }
  std::vector<std::vector<std::uint8_t>> sent;
  std::deque<std::vector<std::uint8_t>> incoming;
};

/// Keeps every message sent to it.
class RecordingSink final : public MessageSink {
 public:
  void Send(const mavlink::Message& m) override { messages.push_back(m); }
  template <class M>
  int Count() const {
    int n = 0;
    for (const auto& m : messages) n += std::holds_alternative<M>(m) ? 1 : 0;
    return n;
  }
  template <class M>
  const M* Last() const {
    for (auto it = messages.rbegin(); it != messages.rend(); ++it) {
      if (const auto* p = std::get_if<M>(&*it)) return p;
    }
    return nullptr;
  }
  std::vector<mavlink::Message> messages;
};

struct FakeEncoders final : Encoders {
  bool Read(EncoderReading& out) override {
    out = reading;
    return ok;
  }
  EncoderReading reading;
  bool ok = true;
};
struct FakeImu final : Imu {
  bool Read(ImuReading& out) override {
    out = reading;
    return ok;
  }
  ImuReading reading;
  bool ok = true;
};
struct FakeMagnetometer final : Magnetometer {
  bool Read(MagReading& out) override {
    out = reading;
    return ok;
  }
  MagReading reading;
  bool ok = true;
};
struct FakeTruth final : TruthSource {
  bool Read(TruthReading& out) override {
    out = reading;
    return true;
  }
  TruthReading reading;
};

}  // namespace ugv::firmware::testing
