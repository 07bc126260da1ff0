// The launch file's rosbag recording of a mission closes into a bag whose
// mission topics read back with the project's message types, and which `ugv import
// rosbag` turns into an identification dataset (the commands and wheel speeds of
// the recorded stretch, one experiment).
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "ros_util.h"
#include "test_util.h"
#include "ugv_ros/APF_cmd.h"
#include "ugv_ros/PWM_cmd.h"

namespace {

bool FileExists(const std::string& path) { return std::ifstream(path).good(); }

// Written after `since`: a bag left by an earlier run is not this run's.
bool WrittenSince(const std::string& path, std::filesystem::file_time_type since) {
  std::error_code ec;
  const auto t = std::filesystem::last_write_time(path, ec);
  return !ec && t >= since;
}

TEST(Bag, RecordedMissionReadsBack) {
  ros::NodeHandle pnh("~");
  const std::string path = ugv_ros::Param<std::string>(pnh, "bag", "");
  ASSERT_FALSE(path.empty());
  // rosbag record writes PATH.active and renames it to PATH when it closes (--duration);
  // this run's bag gets its last write when it closes, seconds after this test started;
  // a bag left by an earlier run is older (a second of slack for coarse file times).
  const auto since = std::filesystem::file_time_type::clock::now() - std::chrono::seconds(1);
  ASSERT_TRUE(ugv_ros::test::WaitFor(
      [&] {
        return FileExists(path) && !FileExists(path + ".active") && WrittenSince(path, since);
      },
      40.0))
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
  std::printf("bag %s: %d APF_output, %d SMC_cmd, %d odometry/filtered\n", path.c_str(), apf, pwm,
              odom);

  const std::string ugv = ugv_ros::Param<std::string>(pnh, "ugv", "");
  ASSERT_TRUE(FileExists(ugv)) << "no ugv executable at '" << ugv << "'";
  const std::string out = path + ".dataset";
  const std::string cmd = ugv + " import rosbag " + path + " --out " + out +
                          " --force --min-duration 1 --validation-every 0";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream csv(out + "/bag_01.csv");
  ASSERT_TRUE(csv.good()) << "no experiment bag_01 in " << out;
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line,
            "time_s,pwm_left_us,pwm_right_us,omega_left_rad_s,omega_right_rad_s,firmware_time_s");
  int rows = 0, moving = 0;
  while (std::getline(csv, line)) {
    ++rows;
    double t = 0, pl = 0, pr = 0, wl = 0, wr = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf", &t, &pl, &pr, &wl, &wr), 5) << line;
    EXPECT_LE(std::abs(pl), 20000.0);
    EXPECT_TRUE(std::isfinite(wl) && std::isfinite(wr));
    moving += std::abs(wl) + std::abs(wr) > 1.0;
  }
  // At least 1 s at 10 Hz, most of it driving.
  EXPECT_GE(rows, 10);
  EXPECT_GE(moving, rows / 2);
  std::printf("ugv import rosbag: %d rows, %d moving\n", rows, moving);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "bag_readback_test");
  ros::AsyncSpinner spinner(1);
  spinner.start();
  return RUN_ALL_TESTS();
}
