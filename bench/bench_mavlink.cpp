// MAVLink codec throughput: parse (frames/s from a mixed byte stream),
// serialise, sign. Targets (issue 5): parse >= 5e6 frames/s, sign >= 1e6/s.

#include <benchmark/benchmark.h>

#include <vector>

#include "ugv/core/rng.h"
#include "ugv/mavlink/link.h"

namespace {

using namespace ugv::mavlink;

/// A stream of telemetry-like frames with 10 % garbage bytes between them.
std::vector<std::uint8_t> MixedStream(int frames, int* valid) {
  Link tx({});
  ugv::Rng rng(42);
  std::vector<std::uint8_t> s;
  std::array<std::uint8_t, kMaxFrameLen> buf{};
  *valid = 0;
  for (int i = 0; i < frames; ++i) {
    Message m;
    switch (i % 4) {
      case 0: m = Heartbeat{}; break;
      case 1: {
        HighresImu imu;
        imu.time_usec = static_cast<std::uint64_t>(i) * 10000;
        imu.gyro_rad_s = {0.01f, 0.02f, 0.3f};
        m = imu;
        break;
      }
      case 2: {
        CommandLong c;
        c.command = kCmdComponentArmDisarm;
        c.param[0] = 1;
        m = c;
        break;
      }
      default: {
        SetActuatorControlTarget a;
        a.controls[0] = 0.4f;
        a.controls[1] = 0.41f;
        m = a;
      }
    }
    const std::size_t n = tx.Pack(m, 0, buf);
    s.insert(s.end(), buf.begin(), buf.begin() + n);
    ++*valid;
    const int garbage = static_cast<int>(rng.Uniform() * 6);
    for (int g = 0; g < garbage; ++g) s.push_back(static_cast<std::uint8_t>(rng.Uniform() * 256));
  }
  return s;
}

void BM_MavlinkParse(benchmark::State& state) {
  int valid = 0;
  const auto stream = MixedStream(4096, &valid);
  FrameParser parser(&KnownCrcExtra);
  std::int64_t frames = 0;
  for (auto _ : state) {
    // Datagram-sized pieces, as the receive thread sees them.
    for (std::size_t pos = 0; pos < stream.size(); pos += 1024) {
      const std::size_t n = std::min<std::size_t>(1024, stream.size() - pos);
      parser.Parse(std::span(stream.data() + pos, n), [&](const FrameView& f) {
        benchmark::DoNotOptimize(f.msgid);
        ++frames;
      });
    }
  }
  state.SetItemsProcessed(frames);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * stream.size()));
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MavlinkParse);

void BM_MavlinkSerialize(benchmark::State& state) {
  Link tx({});
  HighresImu imu;
  imu.time_usec = 1234567;
  imu.acc_m_s2 = {0.1f, 0.0f, 9.81f};
  imu.gyro_rad_s = {0.01f, 0.02f, 0.3f};
  imu.mag_gauss = {0.2f, -0.1f, -0.4f};
  const Message m = imu;
  std::array<std::uint8_t, kMaxFrameLen> buf{};
  for (auto _ : state) {
    benchmark::DoNotOptimize(tx.Pack(m, 0, buf));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_MavlinkSerialize);

void BM_MavlinkSign(benchmark::State& state) {
  SecretKey key{};
  for (std::size_t i = 0; i < key.size(); ++i) key[i] = static_cast<std::uint8_t>(i);
  FrameSigner signer(key, 0);
  std::array<std::uint8_t, kMaxFrameLen> buf{};
  std::array<std::uint8_t, 33> payload{};  // a COMMAND_LONG-sized payload
  payload.fill(0x11);
  const std::size_t n =
      SerializeFrame({}, CommandLong::kId, payload, CommandLong::kCrcExtra, true, buf);
  std::uint64_t ts = 1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(signer.Sign(std::span(buf.data(), n), ts++));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_MavlinkSign);

}  // namespace
