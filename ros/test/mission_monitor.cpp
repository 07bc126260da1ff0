// Watches a full mission launch: the EKF estimate reaches the goal within the
// mission's tolerance before the time-out, the true pose is there too, and the
// EKF position error stays small along the way.
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>

#include <cmath>
#include <map>
#include <mutex>

#include "core_bridge.h"
#include "ros_util.h"
#include "test_util.h"

namespace {

TEST(Mission, ReachesTheGoal) {
  ros::NodeHandle nh, pnh("~");
  const ugv_bridge::MissionInfo mission =
      ugv_bridge::LoadMission(ugv_ros::Param<std::string>(pnh, "mission", "real"));
  const double timeout_s = ugv_ros::NumberParam(pnh, "timeout", 40.0);
  const double max_ekf_error_m = ugv_ros::NumberParam(pnh, "max_ekf_error", 0.1);
  const double max_true_distance_m =
      ugv_ros::NumberParam(pnh, "max_true_distance", mission.goal_tolerance_m + max_ekf_error_m);
  std::mutex mu;
  std::map<double, ugv_bridge::Pose> truth;
  ugv_bridge::Pose last_truth, last_est;
  double worst_ekf_error = 0.0;
  bool reached = false;
  ros::WallTime start, reached_at;
  ros::Subscriber ts = nh.subscribe<nav_msgs::Odometry>(
      "ground_truth", 100, [&](const nav_msgs::Odometry::ConstPtr& m) {
        std::lock_guard<std::mutex> lock(mu);
        last_truth = ugv_ros::PoseFromMsg(m->pose.pose);
        truth[m->header.stamp.toSec()] = last_truth;
      });
  ros::Subscriber es = nh.subscribe<nav_msgs::Odometry>(
      "odometry/filtered", 100, [&](const nav_msgs::Odometry::ConstPtr& m) {
        std::lock_guard<std::mutex> lock(mu);
        last_est = ugv_ros::PoseFromMsg(m->pose.pose);
        const auto it =
            truth.find(m->header.stamp.toSec());  // the EKF publishes at the wheel odometry stamp
        if (it != truth.end())
          worst_ekf_error = std::max(worst_ekf_error, std::hypot(last_est.x_m - it->second.x_m,
                                                                 last_est.y_m - it->second.y_m));
        if (!reached && std::hypot(last_est.x_m - mission.goal_x_m,
                                   last_est.y_m - mission.goal_y_m) <= mission.goal_tolerance_m) {
          reached = true;
          reached_at = ros::WallTime::now();
        }
      });
  ASSERT_TRUE(ugv_ros::test::WaitFor(
      [&] { return ts.getNumPublishers() > 0 && es.getNumPublishers() > 0; }, 20.0));
  start = ros::WallTime::now();
  const bool ok = ugv_ros::test::WaitFor(
      [&] {
        std::lock_guard<std::mutex> lock(mu);
        return reached;
      },
      timeout_s);
  ros::WallDuration(1.0).sleep();  // the robot comes to rest
  std::lock_guard<std::mutex> lock(mu);
  ASSERT_TRUE(ok) << "goal not reached in " << timeout_s << " s; estimate at (" << last_est.x_m
                  << ", " << last_est.y_m << "), truth at (" << last_truth.x_m << ", "
                  << last_truth.y_m << ")";
  const double time_s = (reached_at - start).toSec();
  const double true_distance =
      std::hypot(last_truth.x_m - mission.goal_x_m, last_truth.y_m - mission.goal_y_m);
  RecordProperty("time_to_goal_s", std::to_string(time_s));
  RecordProperty("final_true_distance_m", std::to_string(true_distance));
  RecordProperty("max_ekf_position_error_m", std::to_string(worst_ekf_error));
  std::printf("mission %s: goal after %.2f s, true distance at rest %.3f m, max EKF error %.3f m\n",
              mission.name.c_str(), time_s, true_distance, worst_ekf_error);
  EXPECT_LT(true_distance, max_true_distance_m);
  EXPECT_LT(worst_ekf_error, max_ekf_error_m);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "mission_monitor_test");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  return RUN_ALL_TESTS();
}
