// MAVLink codec throughput: parse (frames/s from a mixed byte stream), parse
// and decode, pack per message, sign. Targets (issue 5): parse >= 5e6
// frames/s, sign >= 1e6/s. docs/benchmarks.md lists the measured figures.
//
// Every benchmark goes through the public API the firmware and the companion
// use (Link::Pack with a mav::Message, FrameParser, DecodeMessage), so the
// figures are those of the real send and receive paths.

#include <benchmark/benchmark.h>

#include <vector>

#include "ugv/core/rng.h"
#include "ugv/mavlink/link.h"

namespace {

using namespace ugv::mavlink;

HighresImu TelemetryImu(std::uint64_t t_us) {
  HighresImu imu;
  imu.time_usec = t_us;
  imu.acc_m_s2 = {0.1f, 0.0f, 9.81f};
  imu.gyro_rad_s = {0.01f, 0.02f, 0.3f};
  imu.mag_gauss = {0.2f, -0.1f, -0.4f};
  return imu;
}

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
      case 0:
        m = Heartbeat{};
        break;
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
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MavlinkParse);

/// The parser plus DecodeMessage of every frame: the receive path without signing.
void BM_MavlinkParseDecode(benchmark::State& state) {
  int valid = 0;
  const auto stream = MixedStream(4096, &valid);
  FrameParser parser(&KnownCrcExtra);
  std::int64_t frames = 0;
  for (auto _ : state) {
    for (std::size_t pos = 0; pos < stream.size(); pos += 1024) {
      const std::size_t n = std::min<std::size_t>(1024, stream.size() - pos);
      parser.Parse(std::span(stream.data() + pos, n), [&](const FrameView& f) {
        const std::optional<Message> m = DecodeMessage(f);
        benchmark::DoNotOptimize(m);
        ++frames;
      });
    }
  }
  state.SetItemsProcessed(frames);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * stream.size()));
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MavlinkParseDecode);

/// Link::Receive: parse, signing policy (no key), decode, callback.
void BM_MavlinkReceive(benchmark::State& state) {
  int valid = 0;
  const auto stream = MixedStream(4096, &valid);
  Link rx({});
  std::int64_t frames = 0;
  for (auto _ : state) {
    for (std::size_t pos = 0; pos < stream.size(); pos += 1024) {
      const std::size_t n = std::min<std::size_t>(1024, stream.size() - pos);
      rx.Receive(std::span(stream.data() + pos, n), 0, [&](const FrameView&, const Message& m) {
        benchmark::DoNotOptimize(&m);
        ++frames;
      });
    }
  }
  state.SetItemsProcessed(frames);
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MavlinkReceive);

/// Link::Pack of one message held in a mav::Message, as the firmware sends it.
void PackLoop(benchmark::State& state, const Message& m) {
  Link tx({});
  std::array<std::uint8_t, kMaxFrameLen> buf{};
  for (auto _ : state) {
    benchmark::DoNotOptimize(tx.Pack(m, 0, buf));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_MavlinkSerialize(benchmark::State& state) { PackLoop(state, TelemetryImu(1234567)); }
BENCHMARK(BM_MavlinkSerialize);

void BM_MavlinkPackHighresImuFull(benchmark::State& state) {
  // Every field non-zero: no truncation, the longest HIGHRES_IMU frame.
  HighresImu imu = TelemetryImu(1234567);
  imu.abs_pressure_hpa = 1013.25f;
  imu.diff_pressure_hpa = 0.5f;
  imu.pressure_alt_m = 120.0f;
  imu.temperature_degc = 21.5f;
  imu.fields_updated = 0x1FF;
  imu.id = 1;
  PackLoop(state, imu);
}
BENCHMARK(BM_MavlinkPackHighresImuFull);

void BM_MavlinkPackHeartbeat(benchmark::State& state) {
  Heartbeat hb;
  hb.base_mode = kModeFlagCustomModeEnabled | kModeFlagSafetyArmed;
  hb.custom_mode = 3;
  PackLoop(state, hb);
}
BENCHMARK(BM_MavlinkPackHeartbeat);

void BM_MavlinkPackSysStatus(benchmark::State& state) {
  SysStatus s;
  s.sensors_present = s.sensors_enabled = s.sensors_health =
      kSensor3dGyro | kSensor3dAccel | kSensor3dMag;
  s.load_permille = 230;
  s.errors_comm = 2;
  PackLoop(state, s);
}
BENCHMARK(BM_MavlinkPackSysStatus);

void BM_MavlinkPackCommandLong(benchmark::State& state) {
  CommandLong c;
  c.command = kCmdComponentArmDisarm;
  c.param[0] = 1;
  c.target_system = 1;
  c.target_component = 1;
  PackLoop(state, c);
}
BENCHMARK(BM_MavlinkPackCommandLong);

void BM_MavlinkPackActuatorTarget(benchmark::State& state) {
  SetActuatorControlTarget a;
  a.time_usec = 1234567;
  a.controls[0] = 0.4f;
  a.controls[1] = 0.41f;
  a.target_system = 1;
  PackLoop(state, a);
}
BENCHMARK(BM_MavlinkPackActuatorTarget);

void BM_MavlinkPackWheelDistance(benchmark::State& state) {
  WheelDistance w;
  w.time_usec = 1234567;
  w.count = 2;
  w.distance_m[0] = 1.25;
  w.distance_m[1] = 1.5;
  PackLoop(state, w);
}
BENCHMARK(BM_MavlinkPackWheelDistance);

void BM_MavlinkPackStatustext(benchmark::State& state) {
  PackLoop(state,
           Statustext::Make(kSeverityWarning, "arming refused: magnetometer not calibrated"));
}
BENCHMARK(BM_MavlinkPackStatustext);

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
