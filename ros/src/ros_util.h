#pragma once
// ROS-side helpers (C++17): message <-> plain-value conversions and strict
// parameter reading. Shared by the nodes and the rostest nodes.
#include <geometry_msgs/Pose.h>
#include <ros/ros.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <string>

#include "core_bridge.h"

namespace ugv_ros {

inline geometry_msgs::Quaternion YawToQuaternion(double yaw_rad) {
  geometry_msgs::Quaternion q;
  q.z = std::sin(0.5 * yaw_rad);
  q.w = std::cos(0.5 * yaw_rad);
  return q;
}

/// Z-Y-X Euler yaw, as the thesis listing's Rotation.as_euler('zyx')[0].
inline double QuaternionToYaw(const geometry_msgs::Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

/// Nodes that stop the firmware themselves on SIGINT or SIGTERM (ros::init with
/// NoSigintHandler): the flag the signals set, and whether to stop.
inline std::atomic<bool> g_stop_requested{false};
inline void InstallStopSignals() {
  struct sigaction sa {};
  sa.sa_handler = [](int) { g_stop_requested.store(true); };
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}
inline bool Stopping() { return g_stop_requested.load() || !ros::ok(); }

inline ugv_bridge::Pose PoseFromMsg(const geometry_msgs::Pose& p) {
  return {p.position.x, p.position.y, ugv_bridge::WrapAngle(QuaternionToYaw(p.orientation))};
}

inline geometry_msgs::Pose PoseToMsg(const ugv_bridge::Pose& p) {
  geometry_msgs::Pose m;
  m.position.x = p.x_m;
  m.position.y = p.y_m;
  m.orientation = YawToQuaternion(p.psi_rad);
  return m;
}

/// A private parameter, or `fallback` when absent; the wrong type is an error
/// naming the parameter (never a silent default).
template <typename T>
T Param(const ros::NodeHandle& pnh, const std::string& name, const T& fallback) {
  if (!pnh.hasParam(name)) return fallback;
  T value;
  if (!pnh.getParam(name, value))
    throw ugv_bridge::Error(pnh.getNamespace() + "/" + name + ": parameter has the wrong type");
  return value;
}

/// A numeric parameter given as int or double.
inline double NumberParam(const ros::NodeHandle& pnh, const std::string& name, double fallback) {
  if (!pnh.hasParam(name)) return fallback;
  double d = 0.0;
  if (pnh.getParam(name, d)) return d;
  int i = 0;
  if (pnh.getParam(name, i)) return i;
  throw ugv_bridge::Error(pnh.getNamespace() + "/" + name + ": expected a number");
}

/// Runs a node body; bad input ends the node with one fatal line and exit code 1.
template <typename Body>
int RunNode(const char* node_name, int argc, char** argv, Body body) {
  ros::init(argc, argv, node_name);
  try {
    body();
  } catch (const ugv_bridge::Error& e) {
    ROS_FATAL("%s: error: %s", ros::this_node::getName().c_str(), e.what());
    return 1;
  }
  return 0;
}

}  // namespace ugv_ros
