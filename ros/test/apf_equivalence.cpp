// apf_node publishes, for each odometry message, the core APF's references for
// that pose, and the mission's goal.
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

namespace {

TEST(ApfNode, ReferencesEqualCoreApf) {
  ros::NodeHandle nh, pnh("~");
  const std::string mission = ugv_ros::Param<std::string>(pnh, "mission", "obstacles");
  const ugv_bridge::MissionInfo info = ugv_bridge::LoadMission(mission);
  std::mutex mu;
  std::vector<ugv_ros::APF_cmd> refs;
  std::vector<geometry_msgs::Pose> goals;
  ros::Subscriber sub =
      nh.subscribe<ugv_ros::APF_cmd>("APF_output", 100, [&](const ugv_ros::APF_cmd::ConstPtr& m) {
        std::lock_guard<std::mutex> lock(mu);
        refs.push_back(*m);
      });
  ros::Subscriber gsub =
      nh.subscribe<geometry_msgs::Pose>("goal", 100, [&](const geometry_msgs::Pose::ConstPtr& m) {
        std::lock_guard<std::mutex> lock(mu);
        goals.push_back(*m);
      });
  ros::Publisher odom = nh.advertise<nav_msgs::Odometry>("odometry/filtered", 10);
  ASSERT_TRUE(ugv_ros::test::WaitFor(
      [&] {
        return odom.getNumSubscribers() > 0 && sub.getNumPublishers() > 0 &&
               gsub.getNumPublishers() > 0;
      },
      20.0));

  // Poses along the obstacle field, including close passes where the repulsion dominates.
  constexpr int kPoses = 50;
  std::map<double, ugv_bridge::Pose> sent;
  const ros::Time t0 = ros::Time::now();
  for (int k = 0; k < kPoses; ++k) {
    const double s = k / static_cast<double>(kPoses - 1);
    const ugv_bridge::Pose pose{6.0 * s, 3.0 * s + 0.4 * std::sin(7.0 * s),
                                ugv_bridge::WrapAngle(0.5 + 4.0 * s)};
    const ros::Time stamp = t0 + ros::Duration(0.1 * k);
    sent[stamp.toSec()] = pose;
    nav_msgs::Odometry o;
    o.header.stamp = stamp;
    o.pose.pose = ugv_ros::PoseToMsg(pose);
    odom.publish(o);
    ros::WallDuration(0.02).sleep();
  }
  ASSERT_TRUE(ugv_ros::test::WaitFor(
      [&] {
        std::lock_guard<std::mutex> lock(mu);
        return refs.size() >= kPoses;
      },
      5.0));

  std::lock_guard<std::mutex> lock(mu);
  ASSERT_EQ(refs.size(), static_cast<std::size_t>(kPoses));
  for (const ugv_ros::APF_cmd& r : refs) {
    const auto it = sent.find(r.header.stamp.toSec());
    ASSERT_NE(it, sent.end());
    const ugv_ros::test::Reference expected = ugv_ros::test::CoreApf(mission, it->second);
    // The yaw goes through a quaternion; 1e-9 absorbs its rounding.
    EXPECT_NEAR(r.Vref, expected.v_ref_m_s, 1e-9);
    EXPECT_NEAR(ugv_bridge::WrapAngle(r.Psiref - expected.psi_ref_rad), 0.0, 1e-9);
  }
  ASSERT_FALSE(goals.empty());
  EXPECT_DOUBLE_EQ(goals.back().position.x, info.goal_x_m);
  EXPECT_DOUBLE_EQ(goals.back().position.y, info.goal_y_m);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "apf_equivalence_test");
  ros::AsyncSpinner spinner(1);
  spinner.start();
  return RUN_ALL_TESTS();
}
