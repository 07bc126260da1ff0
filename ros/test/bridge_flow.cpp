// mavlink_bridge_node against the real firmware process (bridge_flow.test).
// The tests run in order on one firmware run: the start sequence ends armed in
// SYS_RUN_AUTO; the telemetry flows at its rates in the mission frame; a
// forward PWM_cmd drives the twin and the wheel odometry follows the truth;
// when the commands stop the keep-alive stops the robot without a link-loss
// failsafe; SIGINT to the bridge while it drives (what roslaunch sends at
// shutdown) makes it send PWM 0, then SYS_SAFE, then disarm, each accepted, and
// the firmware ends in SYS_SAFE, disarmed, without a failsafe. The test node
// forwards and records the MAVLink traffic between the two (mavlink_tap.h).
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/network.h>
#include <ros/ros.h>
#include <sensor_msgs/Imu.h>
#include <signal.h>
#include <std_msgs/Bool.h>
#include <std_msgs/UInt32.h>
#include <xmlrpcpp/XmlRpcClient.h>

#include <cmath>
#include <fstream>
#include <mutex>

#include "mavlink_tap.h"
#include "ros_util.h"
#include "test_util.h"
#include "ugv_ros/PWM_cmd.h"

namespace {

struct Observer {
  std::mutex mu;
  std::uint32_t state = 0xFFFFFFFFu;
  bool armed = false;
  int wheel_count = 0, imu_count = 0, truth_count = 0, imu_with_heading = 0;
  nav_msgs::Odometry wheel, truth;
  sensor_msgs::Imu imu;
  ros::Subscriber subs[5];

  explicit Observer(ros::NodeHandle& nh) {
    subs[0] = nh.subscribe<std_msgs::UInt32>("firmware/state", 10,
                                             [this](const std_msgs::UInt32::ConstPtr& m) {
                                               std::lock_guard<std::mutex> l(mu);
                                               state = m->data;
                                             });
    subs[1] = nh.subscribe<std_msgs::Bool>("firmware/armed", 10,
                                           [this](const std_msgs::Bool::ConstPtr& m) {
                                             std::lock_guard<std::mutex> l(mu);
                                             armed = m->data;
                                           });
    subs[2] = nh.subscribe<nav_msgs::Odometry>("wheel_odom", 50,
                                               [this](const nav_msgs::Odometry::ConstPtr& m) {
                                                 std::lock_guard<std::mutex> l(mu);
                                                 wheel = *m;
                                                 ++wheel_count;
                                               });
    subs[3] =
        nh.subscribe<sensor_msgs::Imu>("imu/data", 50, [this](const sensor_msgs::Imu::ConstPtr& m) {
          std::lock_guard<std::mutex> l(mu);
          imu = *m;
          ++imu_count;
          if (m->orientation_covariance[0] != -1.0) ++imu_with_heading;
        });
    subs[4] = nh.subscribe<nav_msgs::Odometry>("ground_truth", 200,
                                               [this](const nav_msgs::Odometry::ConstPtr& m) {
                                                 std::lock_guard<std::mutex> l(mu);
                                                 truth = *m;
                                                 ++truth_count;
                                               });
  }
};

Observer* g_obs = nullptr;
ros::Publisher* g_cmd = nullptr;
ugv_ros::test::MavlinkTap* g_tap = nullptr;

void Publish(double left_us, double right_us) {
  ugv_ros::PWM_cmd c;
  c.header.stamp = ros::Time::now();
  c.PWM_left = left_us;
  c.PWM_right = right_us;
  g_cmd->publish(c);
}

TEST(Bridge, StartSequenceEndsArmedInAutoMode) {
  // Calibration (~3 s on the twin) + settle (1 s) + arm + mode, with margin.
  const bool ok = ugv_ros::test::WaitFor(
      [] {
        std::lock_guard<std::mutex> l(g_obs->mu);
        return g_obs->state == 3u && g_obs->armed;
      },
      45.0);
  std::lock_guard<std::mutex> l(g_obs->mu);
  ASSERT_TRUE(ok) << "firmware state " << g_obs->state << ", armed " << g_obs->armed;
}

TEST(Bridge, TelemetryFlowsAtItsRatesInTheMissionFrame) {
  int w0, i0, t0;
  {
    std::lock_guard<std::mutex> l(g_obs->mu);
    w0 = g_obs->wheel_count, i0 = g_obs->imu_count, t0 = g_obs->truth_count;
  }
  ros::WallDuration(2.0).sleep();
  std::lock_guard<std::mutex> l(g_obs->mu);
  // 10 Hz wheel odometry and IMU, 50 Hz truth; at least 75 % arrive on a loaded machine.
  EXPECT_GE(g_obs->wheel_count - w0, 15);
  EXPECT_GE(g_obs->imu_count - i0, 15);
  EXPECT_GE(g_obs->truth_count - t0, 75);
  EXPECT_EQ(g_obs->imu_with_heading, g_obs->imu_count)
      << "the heading was calibrated before arming";
  // At rest at the anchor: the truth is the mission's start (0, 0, 0) to 5 mm / 0.01 rad,
  // the magnetometer heading in the mission frame agrees with it to 0.06 rad (4 sigma of the 0.015
  // rad heading noise).
  const ugv_bridge::Pose t = ugv_ros::PoseFromMsg(g_obs->truth.pose.pose);
  EXPECT_NEAR(t.x_m, 0.0, 0.005);
  EXPECT_NEAR(t.y_m, 0.0, 0.005);
  EXPECT_NEAR(t.psi_rad, 0.0, 0.01);
  const double heading = ugv_ros::QuaternionToYaw(g_obs->imu.orientation);
  EXPECT_NEAR(ugv_bridge::WrapAngle(heading - t.psi_rad), 0.0, 0.06);
  EXPECT_TRUE(std::isfinite(g_obs->imu.angular_velocity.z));
  EXPECT_NEAR(g_obs->wheel.twist.twist.linear.x, 0.0, 1e-9);
  EXPECT_GT(g_obs->wheel.twist.covariance[0], 0.0);
}

TEST(Bridge, ForwardCommandDrivesTheTwinAndOdometryFollowsTheTruth) {
  // 45 % duty on both tracks (PWM 9000 us: ~0.2 m/s on the twin) for 3 s at 10 Hz.
  ros::WallRate rate(10.0);
  for (int k = 0; k < 30; ++k) {
    Publish(9000.0, 9000.0);
    rate.sleep();
  }
  std::lock_guard<std::mutex> l(g_obs->mu);
  const ugv_bridge::Pose t = ugv_ros::PoseFromMsg(g_obs->truth.pose.pose);
  EXPECT_GT(t.x_m, 0.25) << "3 s at ~0.2 m/s";
  const double v_true = g_obs->truth.twist.twist.linear.x;
  EXPECT_GT(v_true, 0.1);
  // The odometry (effective radius 0.02469 m, 10 Hz differences) within 15 % of the true speed.
  EXPECT_NEAR(g_obs->wheel.twist.twist.linear.x, v_true, 0.15 * v_true);
}

TEST(Bridge, StoppedCommandsStopTheRobotWithoutLinkLossFailsafe) {
  // No PWM_cmd now: after command_timeout (0.5 s) the keep-alive sends PWM 0.
  ros::WallDuration(2.5).sleep();
  std::lock_guard<std::mutex> l(g_obs->mu);
  EXPECT_NEAR(g_obs->truth.twist.twist.linear.x, 0.0, 0.01);
  EXPECT_EQ(g_obs->state, 3u)
      << "still SYS_RUN_AUTO: the keep-alive held the 0.5 s link-loss failsafe off";
  EXPECT_TRUE(g_obs->armed);
}

/// The bridge's process id through its XML-RPC API (getPid), as roslaunch knows it; -1 if unknown.
int BridgePid() {
  XmlRpc::XmlRpcValue args, result, uri;
  args[0] = ros::this_node::getName();
  args[1] = "/bridge";
  if (!ros::master::execute("lookupNode", args, result, uri, false)) return -1;
  std::string host;
  std::uint32_t port = 0;
  if (!ros::network::splitURI(static_cast<std::string>(uri), host, port)) return -1;
  XmlRpc::XmlRpcClient client(host.c_str(), static_cast<int>(port), "/");
  XmlRpc::XmlRpcValue a, r;
  a[0] = ros::this_node::getName();
  if (!client.execute("getPid", a, r) || r.getType() != XmlRpc::XmlRpcValue::TypeArray ||
      r.size() < 3 || static_cast<int>(r[0]) != 1)
    return -1;
  return static_cast<int>(r[2]);
}

/// Exited (gone, or a zombie roslaunch has not reaped yet).
bool Exited(int pid) {
  if (kill(pid, 0) != 0) return true;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text;
  std::getline(stat, text);
  const std::size_t close = text.rfind(')');
  return close != std::string::npos && close + 2 < text.size() && text[close + 2] == 'Z';
}

using ugv_ros::test::TapFrame;

/// The first frame at or after `from` that `match` accepts, or frames.size().
template <typename Match>
std::size_t First(const std::vector<TapFrame>& frames, std::size_t from, Match match) {
  for (std::size_t i = from; i < frames.size(); ++i)
    if (match(frames[i])) return i;
  return frames.size();
}

TEST(Bridge, SignalledWhileDrivingItSendsPwmZeroThenSafeModeThenDisarm) {
  constexpr std::uint16_t kSetMode = 176, kArmDisarm = 400;
  constexpr std::uint32_t kSafe = 2, kRunAuto = 3;
  const int pid = BridgePid();
  ASSERT_GT(pid, 0) << "no process id for /bridge";
  // Driving when the signal comes: PWM_cmd (9000, 9000) at 10 Hz for 1 s; the signal
  // follows the last one by 0.1 s (within the 0.5 s command timeout: the keep-alive
  // still repeats it).
  ros::WallRate rate(10.0);
  for (int k = 0; k < 10; ++k) {
    Publish(9000.0, 9000.0);
    rate.sleep();
  }
  const double t_signal = g_tap->Now();
  ASSERT_EQ(kill(pid, SIGINT), 0);
  EXPECT_TRUE(ugv_ros::test::WaitFor([pid] { return Exited(pid); }, 10.0))
      << "the bridge did not exit";
  // The firmware's HEARTBEATs go on through the tap: wait for one after the disarm's ACK.
  auto disarmed_heartbeat = [&](const std::vector<TapFrame>& f) {
    const std::size_t d = First(f, 0, [&](const TapFrame& x) {
      return x.t_s >= t_signal && !x.from_bridge && x.kind == TapFrame::kCommandAck &&
             x.command == kArmDisarm;
    });
    return First(
        f, d, [](const TapFrame& x) { return !x.from_bridge && x.kind == TapFrame::kHeartbeat; });
  };
  std::vector<TapFrame> frames;
  ugv_ros::test::WaitFor(
      [&] {
        frames = g_tap->Frames();
        return disarmed_heartbeat(frames) < frames.size();
      },
      3.0);

  const std::size_t signal = First(frames, 0, [&](const TapFrame& x) { return x.t_s >= t_signal; });
  const auto driving = [](const TapFrame& x) {
    return x.from_bridge && x.kind == TapFrame::kActuatorTarget &&
           (x.control_left != 0.0f || x.control_right != 0.0f);
  };
  const std::size_t drive = First(frames, 0, driving);
  ASSERT_LT(drive, signal)
      << "no SET_ACTUATOR_CONTROL_TARGET with the drive command before the signal";
  EXPECT_NEAR(frames[drive].control_left, 0.45f, 1e-6f) << "PWM 9000 / 20000";

  const std::size_t zero = First(frames, signal, [](const TapFrame& x) {
    return x.from_bridge && x.kind == TapFrame::kActuatorTarget && x.control_left == 0.0f &&
           x.control_right == 0.0f;
  });
  const std::size_t safe = First(frames, signal, [&](const TapFrame& x) {
    return x.from_bridge && x.kind == TapFrame::kCommandLong && x.command == kSetMode;
  });
  const std::size_t disarm = First(frames, signal, [&](const TapFrame& x) {
    return x.from_bridge && x.kind == TapFrame::kCommandLong && x.command == kArmDisarm;
  });
  ASSERT_LT(zero, frames.size()) << "no PWM 0 after the signal";
  ASSERT_LT(safe, frames.size()) << "no COMMAND_LONG 176 (set mode) after the signal";
  ASSERT_LT(disarm, frames.size()) << "no COMMAND_LONG 400 (disarm) after the signal";
  EXPECT_LT(zero, safe) << "PWM 0 comes before the mode change";
  EXPECT_LT(safe, disarm) << "the mode change comes before the disarm";
  EXPECT_FLOAT_EQ(frames[safe].param1, 1.0f) << "base_mode: custom";
  EXPECT_FLOAT_EQ(frames[safe].param2, static_cast<float>(kSafe)) << "custom_mode SYS_SAFE";
  EXPECT_FLOAT_EQ(frames[disarm].param1, 0.0f) << "disarm";
  EXPECT_EQ(First(frames, zero, driving), frames.size()) << "a drive command after PWM 0";
  EXPECT_EQ(First(frames, disarm + 1,
                  [&](const TapFrame& x) {
                    return x.from_bridge && x.kind == TapFrame::kCommandLong &&
                           x.command == kArmDisarm && x.param1 != 0.0f;
                  }),
            frames.size())
      << "an arm command after the disarm";

  // The firmware accepted each, in this order.
  const std::size_t safe_ack = First(frames, safe, [&](const TapFrame& x) {
    return !x.from_bridge && x.kind == TapFrame::kCommandAck && x.command == kSetMode;
  });
  const std::size_t disarm_ack = First(frames, disarm, [&](const TapFrame& x) {
    return !x.from_bridge && x.kind == TapFrame::kCommandAck && x.command == kArmDisarm;
  });
  ASSERT_LT(safe_ack, frames.size()) << "no COMMAND_ACK for the mode change";
  ASSERT_LT(disarm_ack, frames.size()) << "no COMMAND_ACK for the disarm";
  EXPECT_EQ(frames[safe_ack].result, 0) << "SYS_SAFE accepted";
  EXPECT_EQ(frames[disarm_ack].result, 0) << "disarm accepted";
  EXPECT_LT(safe_ack, disarm) << "the disarm waited for the mode change's ACK";

  // The firmware's own view: RUN_AUTO, then SYS_SAFE; disarmed at the end; never a failsafe.
  for (std::size_t i = signal; i < frames.size(); ++i) {
    if (!frames[i].from_bridge && frames[i].kind == TapFrame::kHeartbeat) {
      EXPECT_TRUE(frames[i].custom_mode == kRunAuto || frames[i].custom_mode == kSafe)
          << "firmware state " << frames[i].custom_mode << " after the signal";
    }
  }
  const std::size_t last_hb = disarmed_heartbeat(frames);
  ASSERT_LT(last_hb, frames.size()) << "no firmware HEARTBEAT after the disarm's ACK";
  EXPECT_EQ(frames[last_hb].custom_mode, kSafe);
  EXPECT_FALSE(frames[last_hb].armed);
  const auto ms = [&](std::size_t i) { return 1e3 * (frames[i].t_s - t_signal); };
  std::printf(
      "bridge_flow: after SIGINT: PWM 0 +%.1f ms, SYS_SAFE +%.1f ms (ACK +%.1f ms), disarm +%.1f "
      "ms (ACK "
      "+%.1f ms)\n",
      ms(zero), ms(safe), ms(safe_ack), ms(disarm), ms(disarm_ack));
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "bridge_flow_test");
  ros::NodeHandle nh, pnh("~");
  const auto port = [&](const char* name) {
    return static_cast<int>(ugv_ros::NumberParam(pnh, name, 0));
  };
  ugv_ros::test::MavlinkTap tap(port("tap_bridge_port"), port("bridge_port"), port("tap_fw_port"),
                                port("fw_port"));
  g_tap = &tap;
  Observer obs(nh);
  ros::Publisher cmd = nh.advertise<ugv_ros::PWM_cmd>("SMC_cmd", 10);
  g_obs = &obs;
  g_cmd = &cmd;
  ros::AsyncSpinner spinner(2);
  spinner.start();
  return RUN_ALL_TESTS();
}
