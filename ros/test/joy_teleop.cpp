// rostest node of joy_teleop.test: sensor_msgs/Joy on /joy, published at 20 Hz as
// the `joy` package's joy_node does (autorepeat), drives joy_teleop_node and the
// real firmware; firmware/armed, firmware/state and ground_truth show what happened.
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/Joy.h>
#include <std_msgs/Bool.h>
#include <std_msgs/UInt32.h>

#include <atomic>
#include <cmath>
#include <mutex>
#include <thread>

#include "test_util.h"

namespace {

constexpr std::uint32_t kRunManual = 4, kSafe = 2;  // HEARTBEAT custom_mode
constexpr int kStart = 7, kB = 1;                   // joy_xbox.yaml: arm, stop

struct Watch {
  std::mutex mu;
  bool armed = false, have_state = false, have_truth = false;
  std::uint32_t state = 0;
  double x = 0, y = 0;
};

/// Publishes Joy at 20 Hz from its own thread while `on`; the stick and buttons
/// are set between messages.
class JoyPublisher {
 public:
  explicit JoyPublisher(ros::NodeHandle& nh) : pub_(nh.advertise<sensor_msgs::Joy>("joy", 10)) {
    thread_ = std::thread([this] { Loop(); });
  }
  ~JoyPublisher() {
    done_ = true;
    thread_.join();
  }
  void Set(float forward, int pressed = -1) {
    std::lock_guard<std::mutex> lock(mu_);
    msg_.axes.assign(8, 0.f);
    msg_.axes[1] = forward;
    msg_.buttons.assign(11, 0);
    if (pressed >= 0) msg_.buttons[static_cast<std::size_t>(pressed)] = 1;
  }
  /// A button down for three messages, then up.
  void Press(int button, float forward = 0.f) {
    Set(forward, button);
    ros::WallDuration(0.15).sleep();
    Set(forward);
  }
  void On(bool on) { on_ = on; }

 private:
  void Loop() {
    while (!done_ && ros::ok()) {
      if (on_) {
        std::lock_guard<std::mutex> lock(mu_);
        msg_.header.stamp = ros::Time::now();
        pub_.publish(msg_);
      }
      ros::WallDuration(0.05).sleep();
    }
  }
  ros::Publisher pub_;
  std::mutex mu_;
  sensor_msgs::Joy msg_;
  std::atomic<bool> on_{true}, done_{false};
  std::thread thread_;
};

TEST(JoyTeleop, JoyArmsDrivesStopsOnSilenceAndNeedsReArming) {
  ros::NodeHandle nh;
  Watch w;
  auto armed_sub = nh.subscribe<std_msgs::Bool>("firmware/armed", 10, [&](const auto& m) {
    std::lock_guard<std::mutex> lock(w.mu);
    w.armed = m->data;
  });
  auto state_sub = nh.subscribe<std_msgs::UInt32>("firmware/state", 10, [&](const auto& m) {
    std::lock_guard<std::mutex> lock(w.mu);
    w.state = m->data;
    w.have_state = true;
  });
  auto truth_sub = nh.subscribe<nav_msgs::Odometry>("ground_truth", 10, [&](const auto& m) {
    std::lock_guard<std::mutex> lock(w.mu);
    w.x = m->pose.pose.position.x;
    w.y = m->pose.pose.position.y;
    w.have_truth = true;
  });
  auto is = [&](bool armed, std::uint32_t state) {
    std::lock_guard<std::mutex> lock(w.mu);
    return w.have_state && w.armed == armed && w.state == state;
  };
  auto pose = [&] {
    std::lock_guard<std::mutex> lock(w.mu);
    return std::make_pair(w.x, w.y);
  };
  using ugv_ros::test::WaitFor;
  JoyPublisher joy(nh);
  joy.Set(0.f);
  ASSERT_TRUE(WaitFor([&] { return w.have_truth && is(false, kSafe); }, 30.0))
      << "the node reports the firmware (disarmed, SYS_SAFE)";

  // Start arms (calibrating first on the fresh storage): armed SYS_RUN_MANUAL.
  joy.Press(kStart);
  ASSERT_TRUE(WaitFor([&] { return is(true, kRunManual); }, 20.0));
  ros::WallDuration(1.0).sleep();  // the calibration turn coasts out
  const auto p0 = pose();
  joy.Set(1.f);  // full forward (joy: up = +1)
  ros::WallDuration(2.0).sleep();
  const auto p1 = pose();
  const double moved_m = std::hypot(p1.first - p0.first, p1.second - p0.second);
  std::printf("[ measured ] 2 s of full stick: %.3f m\n", moved_m);
  EXPECT_GT(moved_m, 0.3) << "full stick is PWM 12000 (about 0.3 m/s on the twin)";

  // /joy falls silent with the stick pushed: stopped and disarmed (joy_timeout 0.5 s
  // plus the stop sequence's acknowledged commands).
  joy.On(false);
  const ros::WallTime silent = ros::WallTime::now();
  ASSERT_TRUE(WaitFor([&] { return is(false, kSafe); }, 5.0));
  std::printf("[ measured ] disarmed SYS_SAFE %.2f s after /joy fell silent\n",
              (ros::WallTime::now() - silent).toSec());

  // /joy back with the stick pushed: nothing moves until armed again.
  joy.On(true);
  ros::WallDuration(1.5).sleep();
  EXPECT_TRUE(is(false, kSafe)) << "a pad that comes back does not re-arm by itself";
  const auto p2 = pose();
  ros::WallDuration(0.5).sleep();
  const auto p3 = pose();
  EXPECT_LT(std::hypot(p3.first - p2.first, p3.second - p2.second), 0.01);

  // Armed again with the stick held: held at zero until centred; B stops.
  joy.Press(kStart, 1.f);
  ASSERT_TRUE(WaitFor([&] { return is(true, kRunManual); }, 10.0));
  const auto p4 = pose();
  ros::WallDuration(1.0).sleep();
  const auto p5 = pose();
  EXPECT_LT(std::hypot(p5.first - p4.first, p5.second - p4.second), 0.01)
      << "a stick held while arming is not applied";
  joy.Press(kB);
  EXPECT_TRUE(WaitFor([&] { return is(false, kSafe); }, 5.0));
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "joy_teleop_test");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const int r = RUN_ALL_TESTS();
  spinner.stop();
  ros::shutdown();
  return r;
}
