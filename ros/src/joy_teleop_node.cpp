// joy_teleop_node: a gamepad on ROS drives the firmware by hand. sensor_msgs/Joy
// on /joy (as the `joy` package's joy_node publishes it) -> the project's gamepad
// mapping and driver (joy_link.h, the same code as `ugv teleop --gamepad`) ->
// MANUAL_CONTROL to the firmware's SYS_RUN_MANUAL over MAVLink v2 / UDP.
//
//   in:  joy (sensor_msgs/Joy): axes and buttons by index (~mapping, default
//        config/gamepads/joy_xbox.yaml: left stick forward, right stick turn,
//        Start arms, Back disarms, Guide switches SYS_RUN_AUTO <-> MANUAL, B stops)
//   out: firmware/state (std_msgs/UInt32: HEARTBEAT custom_mode), firmware/armed
//        (std_msgs/Bool), teleop/state (std_msgs/String: "no pad", "disarmed",
//        "manual", "auto"), ground_truth (nav_msgs/Odometry from UGV_TRUTH in the
//        firmware's frame; twin only), each at ~rate (20 Hz)
//
// No Joy for ~joy_timeout (0.5 s) is a lost pad: zero stick at once, SYS_SAFE,
// disarm; when /joy comes back, arm again (and centre the sticks). Run joy_node
// with autorepeat_rate > 1 / joy_timeout (teleop_joy.launch sets 20 Hz), else a
// stick held still looks like a lost pad. The stop button (and SIGINT/SIGTERM)
// stops the robot and ends the node.
//
// Parameters: ~udp_local (127.0.0.1:14550), ~udp_remote (127.0.0.1:14556),
// ~signing_key_file, ~mapping, ~joy_timeout (0.5 s), ~connect_timeout (30 s), ~rate (20 Hz).
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/Joy.h>
#include <std_msgs/Bool.h>
#include <std_msgs/String.h>
#include <std_msgs/UInt32.h>

#include <atomic>
#include <csignal>

#include "joy_link.h"
#include "ros_util.h"

namespace {

using ugv_ros::Stopping;

ugv_bridge::JoyTeleopConfig ReadConfig(const ros::NodeHandle& pnh) {
  ugv_bridge::JoyTeleopConfig c;
  c.udp_local = ugv_ros::Param<std::string>(pnh, "udp_local", c.udp_local);
  c.udp_remote = ugv_ros::Param<std::string>(pnh, "udp_remote", c.udp_remote);
  c.signing_key_file = ugv_ros::Param<std::string>(pnh, "signing_key_file", "");
  c.mapping_file = ugv_ros::Param<std::string>(pnh, "mapping", "");
  c.joy_timeout_s = ugv_ros::NumberParam(pnh, "joy_timeout", c.joy_timeout_s);
  c.connect_timeout_s = ugv_ros::NumberParam(pnh, "connect_timeout", c.connect_timeout_s);
  c.stop = &ugv_ros::g_stop_requested;
  return c;
}

class JoyTeleopNode {
 public:
  JoyTeleopNode()
      : pnh_("~"), link_(ReadConfig(pnh_), [](const std::string& n) {
          ROS_INFO("joy_teleop_node: %s", n.c_str());
        }) {
    rate_hz_ = ugv_ros::NumberParam(pnh_, "rate", 20.0);
    if (!(rate_hz_ > 0.0 && rate_hz_ <= 1000.0))
      throw ugv_bridge::Error(pnh_.getNamespace() + "/rate: must be in (0, 1000] Hz");
    state_pub_ = nh_.advertise<std_msgs::UInt32>("firmware/state", 10, true);
    armed_pub_ = nh_.advertise<std_msgs::Bool>("firmware/armed", 10, true);
    teleop_pub_ = nh_.advertise<std_msgs::String>("teleop/state", 10, true);
    truth_pub_ = nh_.advertise<nav_msgs::Odometry>("ground_truth", 10);
    joy_sub_ = nh_.subscribe("joy", 20, &JoyTeleopNode::OnJoy, this);
  }

  int Run() {
    link_.Connect();
    ROS_INFO("joy_teleop_node: firmware connected; press the arm button (Start) to drive");
    ros::WallRate rate(rate_hz_);
    while (!Stopping() && !link_.quit()) {
      link_.Step();
      Publish();
      rate.sleep();
    }
    const bool ok = link_.Finish();
    Publish();
    if (!ok) ROS_ERROR("joy_teleop_node: the firmware did not confirm SYS_SAFE and disarmed");
    return ok ? 0 : 1;
  }

 private:
  void OnJoy(const sensor_msgs::Joy& j) {
    link_.OnJoy(std::vector<float>(j.axes.begin(), j.axes.end()),
                std::vector<int>(j.buttons.begin(), j.buttons.end()));
  }

  void Publish() {
    const ugv_bridge::FwHeartbeat h = link_.heartbeat();
    std_msgs::UInt32 st;
    st.data = h.custom_mode;
    state_pub_.publish(st);
    std_msgs::Bool armed;
    armed.data = h.armed;
    armed_pub_.publish(armed);
    std_msgs::String t;
    t.data = link_.state();
    teleop_pub_.publish(t);
    if (const auto truth = link_.truth()) {
      nav_msgs::Odometry o;
      o.header.stamp = ros::Time::now();
      o.header.frame_id = "firmware";
      o.child_frame_id = "base_link";
      o.pose.pose = ugv_ros::PoseToMsg({truth->x_m, truth->y_m, truth->psi_rad});
      o.twist.twist.linear.x = truth->v_m_s;
      o.twist.twist.angular.z = truth->omega_rad_s;
      truth_pub_.publish(o);
    }
  }

  ros::NodeHandle nh_, pnh_;
  ugv_bridge::JoyTeleop link_;
  double rate_hz_ = 20.0;
  ros::Publisher state_pub_, armed_pub_, teleop_pub_, truth_pub_;
  ros::Subscriber joy_sub_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "joy_teleop_node", ros::init_options::NoSigintHandler);
  ugv_ros::InstallStopSignals();
  int code = 0;
  try {
    JoyTeleopNode node;
    ros::AsyncSpinner spinner(1);
    spinner.start();
    code = node.Run();
    spinner.stop();
  } catch (const ugv_bridge::LinkError& e) {
    if (!Stopping()) ROS_FATAL("%s: error: %s", ros::this_node::getName().c_str(), e.what());
    code = Stopping() ? 0 : 1;
  } catch (const ugv_bridge::Error& e) {
    ROS_FATAL("%s: error: %s", ros::this_node::getName().c_str(), e.what());
    code = 1;
  }
  ros::shutdown();
  return code;
}
