// The firmware client (client/firmware_client.h): its protocol behaviour against a
// scripted firmware on an in-memory link (deterministic: no sockets, no twin), its
// helpers, and one end-to-end run against the real firmware core.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <condition_variable>
#include <deque>
#include <filesystem>
#include <mutex>
#include <thread>

#include "ugv/client/firmware_client.h"
#include "ugv/client/mission_frame.h"
#include "ugv/client/wheel_speed.h"
#include "ugv/core/error.h"
#include "ugv/firmware/firmware.h"
#include "ugv/firmware/host/twin_hal.h"
#include "ugv/io/udp_socket.h"
#include "ugv/sysid/data/firmware_logs.h"

namespace ugv::client {
namespace {

namespace mav = ugv::mavlink;
using mav::SystemMode;
using ::testing::HasSubstr;
using Steady = std::chrono::steady_clock;

// ---- An in-memory datagram link: two ends, each a DatagramSocket. ----
class MemoryLink {
 public:
  class End final : public io::DatagramSocket {
   public:
    End(MemoryLink& l, int side) : l_(l), side_(side) {}
    bool Send(std::span<const std::uint8_t> d) override {
      Queue& q = l_.q_[1 - side_];
      {
        std::lock_guard lock(q.m);
        q.d.emplace_back(d.begin(), d.end());
      }
      q.cv.notify_all();
      return true;
    }
    long Receive(std::span<std::uint8_t> buf, int timeout_ms) override {
      Queue& q = l_.q_[side_];
      std::unique_lock lock(q.m);
      if (!q.cv.wait_for(lock, std::chrono::milliseconds(timeout_ms), [&] { return !q.d.empty(); }))
        return 0;
      const auto d = std::move(q.d.front());
      q.d.pop_front();
      const std::size_t n = std::min(d.size(), buf.size());
      std::copy_n(d.begin(), n, buf.begin());
      return static_cast<long>(n);
    }

   private:
    MemoryLink& l_;
    int side_;
  };
  End& client() { return a_; }
  End& firmware() { return b_; }

 private:
  struct Queue {
    std::mutex m;
    std::condition_variable cv;
    std::deque<std::vector<std::uint8_t>> d;
  };
  Queue q_[2];
  End a_{*this, 0}, b_{*this, 1};
};

// ---- A scripted firmware: heartbeats and mag headings at 20 Hz, commands by rule. ----
class FakeFirmware {
 public:
  struct Received {
    double t_s;
    mav::Message m;
  };
  // Returns the ACK result to send for a command (nullopt: stay silent).
  using OnCommand =
      std::function<std::optional<std::uint8_t>(FakeFirmware&, const mav::CommandLong&)>;

  /// `calibrated`: the magnetometer state from the first UGV_MAG_HEADING on.
  FakeFirmware(io::DatagramSocket& socket, OnCommand on_command, mav::LinkConfig cfg = {},
               bool calibrated = true)
      : socket_(socket), link_(cfg), on_command_(std::move(on_command)), calibrated_(calibrated) {
    thread_ = std::jthread([this](std::stop_token st) { Loop(st); });
  }
  ~FakeFirmware() {
    thread_.request_stop();
    thread_.join();
  }

  void Set(SystemMode mode, bool armed) {
    std::lock_guard lock(m_);
    mode_ = mode;
    armed_ = armed;
  }
  void SetCalibrated(bool c) {
    std::lock_guard lock(m_);
    calibrated_ = c;
  }
  /// Runs `action` on the firmware's thread `delay_ms` from now (a reply that comes later).
  void Later(int delay_ms, std::function<void()> action) {
    std::lock_guard lock(m_);
    later_.emplace_back(Steady::now() + std::chrono::milliseconds(delay_ms), std::move(action));
  }
  void SendText(const std::string& text) {
    mav::Statustext st;
    st.severity = mav::kSeverityInfo;
    std::copy_n(text.begin(), std::min<std::size_t>(text.size(), st.text.size()), st.text.begin());
    Send(st);
  }
  void Send(const mav::Message& m) {
    std::array<std::uint8_t, mav::kMaxFrameLen> buf{};
    std::lock_guard lock(send_m_);
    const std::size_t n = link_.Pack(m, SigningNow(), buf);
    socket_.Send(std::span<const std::uint8_t>(buf.data(), n));
  }
  std::vector<Received> received() const {
    std::lock_guard lock(m_);
    return received_;
  }
  template <class T>
  std::vector<std::pair<double, T>> Of() const {
    std::vector<std::pair<double, T>> out;
    for (const auto& r : received())
      if (const auto* x = std::get_if<T>(&r.m)) out.emplace_back(r.t_s, *x);
    return out;
  }

 private:
  void Loop(const std::stop_token& st) {
    std::array<std::uint8_t, 2048> buf{};
    auto next = Steady::now();
    while (!st.stop_requested()) {
      std::vector<std::function<void()>> due;
      {
        std::lock_guard lock(m_);
        for (auto it = later_.begin(); it != later_.end();) {
          if (Steady::now() >= it->first) {
            due.push_back(std::move(it->second));
            it = later_.erase(it);
          } else {
            ++it;
          }
        }
      }
      for (auto& action : due) action();
      if (Steady::now() >= next) {
        next += std::chrono::milliseconds(50);
        mav::Heartbeat hb;
        mav::UgvMagHeading mh;
        {
          std::lock_guard lock(m_);
          hb.custom_mode = mav::ToCustomMode(mode_);
          hb.base_mode = static_cast<std::uint8_t>(mav::kModeFlagCustomModeEnabled |
                                                   (armed_ ? mav::kModeFlagSafetyArmed : 0));
          mh.calibrated = calibrated_ ? 1 : 0;
          mh.heading_rad = calibrated_ ? 0.25f : NAN;
        }
        Send(hb);
        Send(mh);
      }
      const long n = socket_.Receive(buf, 5);
      if (n <= 0) continue;
      link_.Receive(
          std::span<const std::uint8_t>(buf.data(), static_cast<std::size_t>(n)), SigningNow(),
          [&](const mav::FrameView&, const mav::Message& m) {
            {
              std::lock_guard lock(m_);
              received_.push_back({std::chrono::duration<double>(Steady::now() - t0_).count(), m});
            }
            if (const auto* c = std::get_if<mav::CommandLong>(&m)) {
              const auto r = on_command_(*this, *c);
              if (!r) return;
              mav::CommandAck ack;
              ack.command = c->command;
              ack.result = *r;
              Send(ack);
            }
          });
    }
  }

  io::DatagramSocket& socket_;
  mav::Link link_;
  OnCommand on_command_;
  bool calibrated_;
  const Steady::time_point t0_ = Steady::now();
  mutable std::mutex m_;
  std::mutex send_m_;
  SystemMode mode_ = SystemMode::kSafe;
  bool armed_ = false;
  std::vector<Received> received_;
  std::vector<std::pair<Steady::time_point, std::function<void()>>> later_;
  std::jthread thread_;
};

// Keeps the fake's state in step with the commands it accepted.
struct StatefulRules {
  SystemMode mode = SystemMode::kSafe;
  bool armed = false;
  std::optional<std::uint8_t> operator()(FakeFirmware& fw, const mav::CommandLong& c) {
    if (c.command == mav::kCmdComponentArmDisarm) armed = c.param[0] > 0.5f;
    if (c.command == mav::kCmdDoSetMode)
      mode = static_cast<SystemMode>(static_cast<int>(c.param[1]));
    fw.Set(mode, armed);
    return mav::kResultAccepted;
  }
};

FirmwareClientConfig FastConfig() {
  FirmwareClientConfig c;
  c.link.sysid = 255;
  c.link.compid = 190;
  c.ack_timeout_s = 0.2;
  c.heartbeat_period_s = 0.1;
  return c;
}

// ---- WheelSpeedEstimator and MissionFrame. ----

TEST(WheelSpeedEstimator, DifferencesOverAtLeastThePeriod) {
  WheelSpeedEstimator w(0.025, 0.1);
  EXPECT_FALSE(w.Update(1'000'000, 0.0, 0.0));       // the first sample starts the interval
  EXPECT_FALSE(w.Update(1'050'000, 0.005, -0.005));  // 50 ms < 100 ms
  const auto s = w.Update(1'100'000, 0.010, -0.020);
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->dt_s, 0.1, 1e-12);
  EXPECT_NEAR(s->left_m_s, 0.1, 1e-9);
  EXPECT_NEAR(s->right_m_s, -0.2, 1e-9);
  EXPECT_NEAR(s->left_rad_s, 0.1 / 0.025, 1e-9);
  EXPECT_NEAR(s->right_rad_s, -0.2 / 0.025, 1e-9);
  // A firmware restart (time went back) restarts the interval; NaN is ignored.
  EXPECT_FALSE(w.Update(500'000, 0.0, 0.0));
  EXPECT_FALSE(w.Update(600'000, NAN, 0.0));
  EXPECT_TRUE(w.Update(600'000, 0.01, 0.01));
  EXPECT_THROW(WheelSpeedEstimator(0.0, 0.1), std::invalid_argument);
  EXPECT_THROW(WheelSpeedEstimator(0.025, -1.0), std::invalid_argument);
}

TEST(WheelSpeedEstimator, ZeroPeriodGivesEverySample) {
  WheelSpeedEstimator w(0.05, 0.0);
  w.Update(0, 0.0, 0.0);
  for (int k = 1; k <= 5; ++k) {
    const auto s = w.Update(static_cast<std::uint64_t>(k) * 20'000, 0.001 * k, 0.002 * k);
    ASSERT_TRUE(s) << k;
    EXPECT_NEAR(s->left_rad_s, 0.001 / 0.02 / 0.05, 1e-9);
  }
}

TEST(MissionFrame, AnchorPoseMapsToTheStartAndMotionIsRotatedWithIt) {
  const Pose2 start{1.0, -2.0, 0.5};
  MissionFrame f(start);
  const Pose2 anchor{3.0, 4.0, -1.0};
  f.Anchor(anchor, 2.0);
  const Pose2 at = f.Truth(anchor);
  EXPECT_NEAR(at.x_m, 1.0, 1e-12);
  EXPECT_NEAR(at.y_m, -2.0, 1e-12);
  EXPECT_NEAR(at.psi_rad, 0.5, 1e-12);
  // One metre ahead of the anchor pose is one metre ahead of the start pose.
  const Pose2 ahead =
      f.Truth({anchor.x_m + std::cos(anchor.psi_rad), anchor.y_m + std::sin(anchor.psi_rad), -1.0});
  EXPECT_NEAR(ahead.x_m, 1.0 + std::cos(0.5), 1e-12);
  EXPECT_NEAR(ahead.y_m, -2.0 + std::sin(0.5), 1e-12);
  // Headings: the anchor's heading is the start heading.
  EXPECT_NEAR(f.Heading(2.0), 0.5, 1e-12);
  EXPECT_NEAR(f.Heading(2.3), 0.8, 1e-12);
  EXPECT_NEAR(f.psi_north_rad(), -1.5, 1e-12);
  // A fixed north is kept by Anchor; without a truth anchor truth passes through.
  MissionFrame fixed(start, 0.1);
  fixed.Anchor(std::nullopt, 2.0);
  EXPECT_NEAR(fixed.Heading(0.2), 0.3, 1e-12);
  const Pose2 p = fixed.Truth({5.0, 6.0, 0.7});
  EXPECT_EQ(p.x_m, 5.0);
  EXPECT_EQ(p.psi_rad, 0.7);
}

// ---- The client against the scripted firmware. ----

TEST(FirmwareClient, SendsHeartbeatsOfItsTypeAtThePeriod) {
  MemoryLink link;
  FakeFirmware fw(link.firmware(), StatefulRules{});
  FirmwareClientConfig c = FastConfig();
  c.heartbeat_type = mav::kMavTypeGcs;
  {
    FirmwareClient client(link.client(), c);
    std::this_thread::sleep_for(std::chrono::milliseconds(550));
  }
  const auto hbs = fw.Of<mav::Heartbeat>();
  // 0.1 s period over 0.55 s: 6 (the first at once); scheduling slack on a loaded machine.
  EXPECT_GE(hbs.size(), 4u);
  EXPECT_LE(hbs.size(), 7u);
  for (const auto& [t, hb] : hbs) EXPECT_EQ(hb.type, mav::kMavTypeGcs);
}

TEST(FirmwareClient, TelemetryIsCachedAndOnlyTheTargetSystemCounts) {
  MemoryLink link;
  FakeFirmware fw(link.firmware(), StatefulRules{});
  mav::LinkConfig other;
  other.sysid = 7;
  std::atomic<int> seen{0};
  FirmwareClient client(link.client(), FastConfig(),
                        [&](const mav::FrameView& f, const mav::Message&) {
                          EXPECT_EQ(f.sysid, 1);
                          ++seen;
                        });
  ASSERT_TRUE(
      client.WaitFor([](const Telemetry& t) { return t.heartbeat && t.mag_calibrated; }, 2.0));
  // A frame of system 7 (another vehicle on the network) is not taken.
  {
    mav::Link l7(other);
    std::array<std::uint8_t, mav::kMaxFrameLen> buf{};
    mav::Heartbeat hb;
    hb.custom_mode = 4;
    const std::size_t n = l7.Pack(hb, SigningNow(), buf);
    link.firmware().Send(std::span<const std::uint8_t>(buf.data(), n));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(120));
  const Telemetry t = client.telemetry();
  EXPECT_TRUE(t.InMode(SystemMode::kSafe));
  EXPECT_EQ(t.ModeName(), "SYS_SAFE");
  EXPECT_FALSE(t.armed);
  EXPECT_TRUE(*t.mag_calibrated);
  EXPECT_FLOAT_EQ(static_cast<float>(t.mag_heading_rad), 0.25f);
  EXPECT_LT(t.SecondsSinceMessage(), 0.2);
  EXPECT_GT(seen.load(), 0);
}

TEST(FirmwareClient, CommandIsRetriedUntilAcknowledged) {
  MemoryLink link;
  int calls = 0;
  FakeFirmware fw(link.firmware(),
                  [&](FakeFirmware&, const mav::CommandLong&) -> std::optional<std::uint8_t> {
                    if (++calls < 3) return std::nullopt;  // the first two get lost
                    return mav::kResultAccepted;
                  });
  FirmwareClient client(link.client(), FastConfig());
  const CommandResult r = client.Arm(true);
  EXPECT_TRUE(r.accepted()) << r.reason;
  const auto cmds = fw.Of<mav::CommandLong>();
  ASSERT_EQ(cmds.size(), 3u);
  for (std::size_t k = 0; k < cmds.size(); ++k) {
    EXPECT_EQ(cmds[k].second.confirmation, k);  // MAVLink: confirmation counts the retries
    EXPECT_EQ(cmds[k].second.command, mav::kCmdComponentArmDisarm);
    EXPECT_EQ(cmds[k].second.target_system, 1);
  }
  // 0.2 s per attempt.
  EXPECT_NEAR(cmds[2].first - cmds[0].first, 0.4, 0.15);
}

TEST(FirmwareClient, RefusalCarriesTheFirmwaresReason) {
  MemoryLink link;
  FakeFirmware fw(
      link.firmware(), [](FakeFirmware& f, const mav::CommandLong&) -> std::optional<std::uint8_t> {
        // The firmware acknowledges first, then says why (commander.cpp's order).
        f.Later(30, [&f] { f.SendText("arming refused: magnetometer not calibrated"); });
        return mav::kResultDenied;
      });
  FirmwareClient client(link.client(), FastConfig());
  const CommandResult r = client.Arm(true);
  ASSERT_TRUE(r.result);
  EXPECT_EQ(*r.result, mav::kResultDenied);
  EXPECT_EQ(r.reason, "arming refused: magnetometer not calibrated");
  EXPECT_EQ(ResultName(r.result), "DENIED");
}

TEST(FirmwareClient, NoAnswerFromASigningFirmwareHintsAtTheKey) {
  MemoryLink link;
  mav::LinkConfig signing;
  signing.key = mav::SecretKey{};
  signing.key->fill(7);
  FakeFirmware fw(
      link.firmware(),
      [](FakeFirmware&, const mav::CommandLong&) { return std::optional<std::uint8_t>(); },
      signing);
  FirmwareClient client(link.client(), FastConfig());
  ASSERT_TRUE(client.WaitFor([](const Telemetry& t) { return t.heartbeat; }, 2.0));
  EXPECT_TRUE(client.telemetry().signed_frames);
  const CommandResult r = client.SetMode(SystemMode::kRunAuto, 0.05, 2);
  EXPECT_FALSE(r.result);
  EXPECT_THAT(r.reason, HasSubstr("no COMMAND_ACK for selecting SYS_RUN_AUTO"));
  EXPECT_THAT(r.reason, HasSubstr("signs its frames"));
}

TEST(FirmwareClient, KeepAliveRepeatsTheCommandAndZeroesItWhenStale) {
  MemoryLink link;
  FakeFirmware fw(link.firmware(), StatefulRules{});
  FirmwareClientConfig c = FastConfig();
  c.keepalive_period_s = 0.05;
  c.command_timeout_s = 0.3;
  FirmwareClient client(link.client(), c);
  client.SetKeepAlive(true);
  client.SendPwm(1000.0, -2000.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  client.SetKeepAlive(false);
  const auto cmds = fw.Of<mav::SetActuatorControlTarget>();
  ASSERT_GE(cmds.size(), 8u);
  const double t0 = cmds.front().first;
  int fresh = 0, zero = 0;
  for (const auto& [t, a] : cmds) {
    if (t - t0 < 0.25) {
      EXPECT_FLOAT_EQ(a.controls[0], 0.05f);
      EXPECT_FLOAT_EQ(a.controls[1], -0.1f);
      ++fresh;
    } else if (t - t0 > 0.35) {
      EXPECT_EQ(a.controls[0], 0.0f);
      EXPECT_EQ(a.controls[1], 0.0f);
      ++zero;
    }
  }
  EXPECT_GE(fresh, 4);  // every 0.05 s within the 0.3 s timeout
  EXPECT_GE(zero, 3);
  // Not more often than the period (0.6 s / 0.05 s = 12, + the command itself + slack;
  // receive times are no measure of the spacing: a starved receiver takes two at once).
  EXPECT_LE(cmds.size(), 14u);
}

TEST(FirmwareClient, StartCalibratesArmsRunsTheHookAndSelectsTheMode) {
  MemoryLink link;
  StatefulRules rules;
  FakeFirmware fw(
      link.firmware(),
      [&](FakeFirmware& f, const mav::CommandLong& c) -> std::optional<std::uint8_t> {
        if (c.command == mav::kCmdPreflightCalibration) {
          f.Set(SystemMode::kCalibrating, false);
          f.Later(200, [&f] {
            f.SendText("calibration done: hard iron (1.00, 2.00) uT");
            f.SetCalibrated(true);
            f.Set(SystemMode::kSafe, false);
          });
          return mav::kResultAccepted;
        }
        return rules(f, c);
      },
      {}, false);
  FirmwareClient client(link.client(), FastConfig());
  StartOptions o;
  o.mode = SystemMode::kRunManual;
  o.link_wait_s = 2.0;
  o.settle_s = 0.05;
  std::vector<std::string> steps;
  o.progress = [&](const std::string& s) { steps.push_back(s); };
  int commands_at_hook = -1;
  o.on_armed = [&] { commands_at_hook = static_cast<int>(fw.Of<mav::CommandLong>().size()); };
  const StartResult r = client.Start(o);
  ASSERT_TRUE(r.ok()) << r.failure << ": " << r.message;
  EXPECT_TRUE(r.calibrated_here);
  EXPECT_TRUE(r.armed);
  EXPECT_EQ(r.calibration_message, "calibration done: hard iron (1.00, 2.00) uT");
  ASSERT_EQ(steps.size(), 2u);
  EXPECT_THAT(steps[0], HasSubstr("uncalibrated"));
  const auto cmds = fw.Of<mav::CommandLong>();
  ASSERT_EQ(cmds.size(), 3u);
  EXPECT_EQ(cmds[0].second.command, mav::kCmdPreflightCalibration);
  EXPECT_EQ(cmds[0].second.param[1], 1.0f);  // magnetometer
  EXPECT_EQ(cmds[1].second.command, mav::kCmdComponentArmDisarm);
  EXPECT_EQ(cmds[2].second.command, mav::kCmdDoSetMode);
  EXPECT_EQ(cmds[2].second.param[1], 4.0f);  // SYS_RUN_MANUAL
  EXPECT_EQ(commands_at_hook, 2);            // after arming, before the mode
  const Telemetry t = client.telemetry();
  EXPECT_TRUE(t.armed);
  EXPECT_TRUE(t.InMode(SystemMode::kRunManual));

  // Stop: zero command first, then SYS_SAFE, then disarm.
  client.SendManualControl(300, -100);
  const StopResult s = client.Stop();
  EXPECT_TRUE(s.ok);
  const auto all = fw.received();
  std::vector<std::string> order;
  for (const auto& rcv : all) {
    if (const auto* mc = std::get_if<mav::ManualControl>(&rcv.m))
      order.push_back(mc->x == 0 ? "zero" : "drive");
    if (const auto* c = std::get_if<mav::CommandLong>(&rcv.m);
        c && c->command != mav::kCmdPreflightCalibration)
      order.push_back(c->command == mav::kCmdDoSetMode ? (c->param[1] == 2.0f ? "safe" : "mode")
                                                       : (c->param[0] > 0 ? "arm" : "disarm"));
  }
  const std::vector<std::string> want = {"arm", "mode", "drive", "zero", "safe", "disarm"};
  EXPECT_EQ(order, want);
  EXPECT_FALSE(client.telemetry().armed);
}

TEST(FirmwareClient, StartReportsTheCalibrationFailureAndArmingRefusal) {
  {
    MemoryLink link;
    FakeFirmware fw(
        link.firmware(),
        [](FakeFirmware& f, const mav::CommandLong&) -> std::optional<std::uint8_t> {
          f.Later(50, [&f] { f.SendText("calibration failed: timed out after 20 s"); });
          return mav::kResultAccepted;
        },
        {}, false);
    FirmwareClient client(link.client(), FastConfig());
    const StartResult r = client.Start({});
    EXPECT_EQ(r.failure, "calibration-failed");
    EXPECT_EQ(r.message, "calibration failed: timed out after 20 s");
    EXPECT_FALSE(r.armed);
  }
  {
    MemoryLink link;
    FakeFirmware fw(link.firmware(),
                    [](FakeFirmware& f, const mav::CommandLong&) -> std::optional<std::uint8_t> {
                      f.SendText("arming refused: state does not allow arming");
                      return mav::kResultDenied;
                    });
    FirmwareClient client(link.client(), FastConfig());
    StartOptions o;
    bool hook = false;
    o.on_armed = [&] { hook = true; };
    const StartResult r = client.Start(o);
    EXPECT_EQ(r.failure, "arming-refused");
    EXPECT_EQ(r.message, "arming refused: state does not allow arming");
    EXPECT_FALSE(hook);
  }
}

TEST(FirmwareClient, NoFirmwareIsNoLinkAndAStopFlagEndsTheWait) {
  MemoryLink link;
  FirmwareClientConfig c = FastConfig();
  std::atomic<bool> stop{false};
  c.stop = &stop;
  FirmwareClient client(link.client(), c);
  StartOptions o;
  o.link_wait_s = 0.2;
  StartResult r = client.Start(o);
  EXPECT_EQ(r.failure, "no-link");
  EXPECT_THAT(r.message, HasSubstr("no HEARTBEAT from the firmware (system 1) within 0.2 s"));
  o.link_wait_s = 30.0;
  std::jthread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    stop.store(true);
  });
  const auto t0 = Steady::now();
  r = client.Start(o);
  EXPECT_EQ(r.failure, "interrupted");
  EXPECT_LT(std::chrono::duration<double>(Steady::now() - t0).count(), 1.0);
}

TEST(FirmwareClient, BadConfigurationIsRefused) {
  MemoryLink link;
  FirmwareClientConfig c = FastConfig();
  c.keepalive_period_s = 0.6;
  EXPECT_THROW(FirmwareClient(link.client(), c), InputError);
  c = FastConfig();
  c.link.require_signing = true;
  EXPECT_THROW(FirmwareClient(link.client(), c), InputError);
  c = FastConfig();
  c.wheel_radius_m = -1;
  EXPECT_THROW(FirmwareClient(link.client(), c), InputError);
}

// ---- End to end against the real firmware core on the twin. ----

TEST(FirmwareClientEndToEnd, StartDriveAndStopOnTheRealFirmware) {
  namespace fw = ugv::firmware;
  namespace host = ugv::firmware::host;
  const auto dir =
      std::filesystem::temp_directory_path() / ("ugv_client_e2e_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const int client_port = io::FreeUdpPort();
  host::HostHalOptions ho;
  ho.storage_dir = dir.string();
  ho.udp_local = {"127.0.0.1", 0};
  ho.udp_remote = {"127.0.0.1", client_port};
  host::HostHal hal(ho);
  fw::FirmwareOptions fo;
  fo.wheel_radius_m = hal.world().params().geometry.wheel_radius_m;
  fw::Firmware firmware(hal.hal(), fo);
  std::thread runner([&] { firmware.Run(); });

  io::UdpSocket socket({"127.0.0.1", client_port}, {"127.0.0.1", hal.socket().local_port()});
  FirmwareClientConfig c;
  c.link.sysid = 255;
  c.link.compid = 190;
  c.wheel_radius_m = fo.wheel_radius_m;
  c.command_timeout_s = 0.5;
  {
    FirmwareClient client(socket, c);
    StartOptions o;
    o.link_wait_s = 5.0;
    o.settle_s = 0.2;
    o.on_armed = [&] {
      client.SendPwm(0.0, 0.0);
      client.SetKeepAlive(true);
    };
    // The storage is empty: the start runs the magnetometer calibration (the twin turns).
    const StartResult r = client.Start(o);
    ASSERT_TRUE(r.ok()) << r.failure << ": " << r.message;
    EXPECT_TRUE(r.calibrated_here);
    EXPECT_THAT(r.calibration_message, HasSubstr("calibration done"));
    EXPECT_TRUE(client.telemetry().InMode(SystemMode::kRunAuto));
    // Drive forward for 1 s (the command repeated by the caller at 10 Hz, as the companion does).
    const double x0 = client.telemetry().truth->pose.x_m, y0 = client.telemetry().truth->pose.y_m;
    for (int k = 0; k < 10; ++k) {
      client.SendPwm(9000.0, 9000.0);
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    const Telemetry moving = client.telemetry();
    ASSERT_TRUE(moving.wheels);
    EXPECT_GT(moving.wheels->left_rad_s, 1.0);
    EXPECT_GT(moving.wheels->right_rad_s, 1.0);
    const double moved = std::hypot(moving.truth->pose.x_m - x0, moving.truth->pose.y_m - y0);
    EXPECT_GT(moved, 0.05) << "the twin moved under the PWM command";
    const StopResult s = client.Stop();
    EXPECT_TRUE(s.ok) << s.safe.reason << " / " << s.disarm.reason;
    EXPECT_TRUE(client.telemetry().InMode(SystemMode::kSafe));
    EXPECT_FALSE(client.telemetry().armed);
    EXPECT_FALSE(client.telemetry().failure_seen);
    EXPECT_GT(client.counters().accepted, 50u);
    EXPECT_EQ(client.counters().bad_checksum, 0u);
  }
  firmware.RequestStop(fw::StopReason::kExternal);
  runner.join();

  // The firmware's own logs of this drive import as one auto-mode experiment: ~1 s at
  // PWM 9000 (the command) with the sprockets turning, after the PWM-0 keep-alive.
  FirmwareLogImportOptions io;
  io.min_duration_s = 0.5;
  const FirmwareLogImport logs = ImportFirmwareLogs(dir.string(), io);
  ASSERT_EQ(logs.experiments.size(), 1u);
  const FirmwareExperiment& e = logs.experiments[0];
  EXPECT_EQ(e.mode, "auto");
  const auto driven = std::count(e.pwm_left_us.begin(), e.pwm_left_us.end(), 9000.0);
  EXPECT_GE(driven, 8);
  EXPECT_LE(driven, 12);
  EXPECT_GT(*std::max_element(e.omega_left_rad_s.begin(), e.omega_left_rad_s.end()), 1.0);
  EXPECT_GT(*std::max_element(e.omega_right_rad_s.begin(), e.omega_right_rad_s.end()), 1.0);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ugv::client
