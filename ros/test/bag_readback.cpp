// The launch file's rosbag recording of a mission closes into a bag whose
// mission topics read back with the project's message types.
#include <cmath>
#include <fstream>

#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include "ros_util.h"
#include "test_util.h"
#include "ugv_ros/APF_cmd.h"
#include "ugv_ros/PWM_cmd.h"

namespace {

bool FileExists(const std::string& path) { return std::ifstream(path).good(); }

TEST(Bag, RecordedMissionReadsBack) {
  ros::NodeHandle pnh("~");
  const std::string path = ugv_ros::Param<std::string>(pnh, "bag", "");
  ASSERT_FALSE(path.empty());
  // rosbag record writes PATH.active and renames it to PATH when it closes (--duration).
  ASSERT_TRUE(ugv_ros::test::WaitFor([&] { return FileExists(path) && !FileExists(path + ".active"); }, 40.0))
      << "bag " << path << " was not closed";
  rosbag::Bag bag(path, rosbag::bagmode::Read);
  int apf = 0, pwm = 0, odom = 0;
  double last_apf_stamp = 0.0;
  for (const rosbag::MessageInstance& m : rosbag::View(bag)) {
    if (m.getTopic() == "/APF_output") {
      const auto a = m.instantiate<ugv_ros::APF_cmd>();
      ASSERT_TRUE(a != nullptr);
      EXPECT_TRUE(std::isfinite(a->Vref) && std::isfinite(a->Psiref));
      EXPECT_GE(a->header.stamp.toSec(), last_apf_stamp);
      last_apf_stamp = a->header.stamp.toSec();
      ++apf;
    } else if (m.getTopic() == "/SMC_cmd") {
      const auto p = m.instantiate<ugv_ros::PWM_cmd>();
      ASSERT_TRUE(p != nullptr);
      EXPECT_LE(std::abs(p->PWM_left), 20000.0);
      EXPECT_LE(std::abs(p->PWM_right), 20000.0);
      ++pwm;
    } else if (m.getTopic() == "/odometry/filtered") {
      ASSERT_TRUE(m.instantiate<nav_msgs::Odometry>() != nullptr);
      ++odom;
    }
  }
  bag.close();
  // 4 s at 10 Hz: allow for the nodes' start-up.
  EXPECT_GE(apf, 20);
  EXPECT_GE(pwm, 20);
  EXPECT_GE(odom, 20);
  std::printf("bag %s: %d APF_output, %d SMC_cmd, %d odometry/filtered\n", path.c_str(), apf, pwm, odom);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "bag_readback_test");
  ros::AsyncSpinner spinner(1);
  spinner.start();
  return RUN_ALL_TESTS();
}
