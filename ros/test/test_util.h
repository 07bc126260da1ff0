#pragma once
// Helpers for the rostest gtest nodes.
#include <ros/ros.h>

#include <functional>

namespace ugv_ros::test {

/// Spins (an AsyncSpinner must run) until `done` or `timeout_s` wall seconds pass.
inline bool WaitFor(const std::function<bool()>& done, double timeout_s) {
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::ok() && ros::WallTime::now() < end) {
    if (done()) return true;
    ros::WallDuration(0.01).sleep();
  }
  return done();
}

}  // namespace ugv_ros::test
