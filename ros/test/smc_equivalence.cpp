// smc_node publishes, for each synchronised (APF_output, odometry, goal) set,
// exactly what the core controller computes on the same inputs in the same order.
#include <geometry_msgs/Pose.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>

#include <cmath>
#include <map>
#include <mutex>
#include <vector>

#include "core_expected.h"
#include "ros_util.h"
#include "test_util.h"
#include "ugv_ros/APF_cmd.h"
#include "ugv_ros/PWM_cmd.h"

namespace {

using ugv_ros::test::InputSet;

/// A drive with turning references: psi_d sweeps across +-pi (wrap), V_d varies.
InputSet MakeSet(int k) {
  const double t = 0.1 * k;
  InputSet s;
  s.pose = {0.12 * t, 0.3 * std::sin(0.4 * t), ugv_bridge::WrapAngle(0.2 + 0.35 * t)};
  s.v_m_s = 0.12 + 0.02 * std::sin(t);
  s.omega_rad_s = 0.05 * std::cos(0.7 * t);
  s.v_ref_m_s = 0.2 + 0.15 * std::sin(0.5 * t);
  s.psi_ref_rad = ugv_bridge::WrapAngle(0.3 + 0.4 * t);
  return s;
}

// smc_node's three inputs and its output, connected.
struct SmcIo {
  ros::NodeHandle nh;
  std::mutex mu;
  std::vector<ugv_ros::PWM_cmd> received;
  ros::Subscriber sub =
      nh.subscribe<ugv_ros::PWM_cmd>("SMC_cmd", 100, [this](const ugv_ros::PWM_cmd::ConstPtr& m) {
        std::lock_guard<std::mutex> lock(mu);
        received.push_back(*m);
      });
  ros::Publisher apf = nh.advertise<ugv_ros::APF_cmd>("APF_output", 10);
  ros::Publisher odom = nh.advertise<nav_msgs::Odometry>("odometry/filtered", 10);
  ros::Publisher goal = nh.advertise<geometry_msgs::Pose>("goal", 10);

  bool Connect() {
    return ugv_ros::test::WaitFor(
        [&] {
          return apf.getNumSubscribers() > 0 && odom.getNumSubscribers() > 0 &&
                 goal.getNumSubscribers() > 0 && sub.getNumPublishers() > 0;
        },
        20.0);
  }
  // One synchronised set stamped `stamp`; the goal far away (stop_at_goal never triggers).
  void Publish(const InputSet& s, const ros::Time& stamp) {
    nav_msgs::Odometry o;
    o.header.stamp = stamp;
    o.pose.pose = ugv_ros::PoseToMsg(s.pose);
    o.twist.twist.linear.x = s.v_m_s;
    o.twist.twist.angular.z = s.omega_rad_s;
    ugv_ros::APF_cmd a;
    a.header.stamp = stamp;
    a.Vref = s.v_ref_m_s;
    a.Psiref = s.psi_ref_rad;
    geometry_msgs::Pose g;
    g.position.x = 100.0;
    g.position.y = 100.0;
    g.orientation.w = 1.0;
    apf.publish(a);
    odom.publish(o);
    goal.publish(g);
  }
  // Waits up to 3 s for `n` outputs; the outputs received so far, under the lock.
  std::vector<ugv_ros::PWM_cmd> Await(std::size_t n) {
    ugv_ros::test::WaitFor(
        [&] {
          std::lock_guard<std::mutex> lock(mu);
          return received.size() >= n;
        },
        3.0);
    std::lock_guard<std::mutex> lock(mu);
    return received;
  }
};

TEST(SmcNode, OutputEqualsCoreControllerOnTheSameInputs) {
  ros::NodeHandle pnh("~");
  const std::string name = ugv_ros::Param<std::string>(pnh, "controller", "smc");
  SmcIo io;
  ASSERT_TRUE(io.Connect()) << "smc_node did not connect";

  constexpr int kSets = 60;
  std::map<double, InputSet> sent;
  const ros::Time t0 = ros::Time::now();
  ros::Rate rate(10.0);
  for (int k = 0; k < kSets; ++k) {
    const InputSet s = MakeSet(k);
    const ros::Time stamp = t0 + ros::Duration(0.1 * k);
    sent[stamp.toSec()] = s;
    io.Publish(s, stamp);
    rate.sleep();
  }
  const std::vector<ugv_ros::PWM_cmd> received = io.Await(kSets - 1);
  // The synchroniser drops a set whose three messages a starved process delivers too
  // far apart (measured: 0-3 of 60 on an idle 2-core machine, up to 5 under a parallel
  // build); what this test checks is that every set that comes through is computed
  // exactly as the core computes it.
  ASSERT_GE(received.size(), static_cast<std::size_t>(kSets * 3 / 4))
      << "sets lost by the synchroniser";
  std::vector<InputSet> used;
  for (const ugv_ros::PWM_cmd& out : received) {
    const auto it = sent.find(out.header.stamp.toSec());
    ASSERT_NE(it, sent.end()) << "output stamped with an odometry stamp that was never sent";
    used.push_back(it->second);
  }
  const std::vector<ugv_ros::test::Pwm> expected = ugv_ros::test::CoreControllerPwm(name, used);
  ASSERT_EQ(expected.size(), received.size());
  double last_stamp = -1.0;
  for (const ugv_ros::PWM_cmd& out : received) {
    const double stamp = out.header.stamp.toSec();
    ASSERT_GT(stamp, last_stamp) << "each set once, in order";
    last_stamp = stamp;
    const ugv_ros::test::Pwm& e = expected[static_cast<std::size_t>(&out - received.data())];
    // The yaw goes through a quaternion: 1e-6 us absorbs its rounding (PWM ~1e4 us).
    EXPECT_NEAR(out.PWM_left, e.left_us, 1e-6) << name << " at t=" << stamp - t0.toSec();
    EXPECT_NEAR(out.PWM_right, e.right_us, 1e-6) << name << " at t=" << stamp - t0.toSec();
  }
}

// An estimate no estimator gives (a NaN speed) is not handed to the laws: the node
// publishes PWM 0 for it, and computes again once the estimate is plausible.
TEST(SmcNode, AnImplausibleEstimateStopsTheMotors) {
  SmcIo io;
  ASSERT_TRUE(io.Connect()) << "smc_node did not connect";
  constexpr int kSets = 20;  // the first half with a NaN speed
  std::map<double, bool> nan_at;
  const ros::Time t0 = ros::Time::now();
  ros::Rate rate(10.0);
  for (int k = 0; k < kSets; ++k) {
    InputSet s = MakeSet(k);
    if (k < kSets / 2) s.v_m_s = std::nan("");
    const ros::Time stamp = t0 + ros::Duration(0.1 * k);
    nan_at[stamp.toSec()] = k < kSets / 2;
    io.Publish(s, stamp);
    rate.sleep();
  }
  int refused = 0, computed = 0;
  for (const ugv_ros::PWM_cmd& out : io.Await(kSets - 1)) {
    const auto it = nan_at.find(out.header.stamp.toSec());
    if (it == nan_at.end()) continue;  // a set of the previous test, late
    if (it->second) {
      EXPECT_EQ(out.PWM_left, 0.0);
      EXPECT_EQ(out.PWM_right, 0.0);
      ++refused;
    } else {
      EXPECT_TRUE(std::isfinite(out.PWM_left) && std::isfinite(out.PWM_right));
      computed += out.PWM_left != 0.0 || out.PWM_right != 0.0;
    }
  }
  EXPECT_GE(refused, kSets / 4) << "sets with a NaN speed that came through";
  EXPECT_GE(computed, kSets / 4) << "plausible sets computed again";
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "smc_equivalence_test");
  ros::AsyncSpinner spinner(1);
  spinner.start();
  return RUN_ALL_TESTS();
}
