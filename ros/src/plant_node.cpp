// plant_node: the robot in simulation. Runs the digital twin (or an identified
// plant model file) at the mission's sample time in real time, driven by
// PWM_cmd, and publishes what the robot's drivers would:
//
//   in:  SMC_cmd (ugv_ros/PWM_cmd; ~command_topic); a command older than
//        ~command_timeout counts as zero (motor failsafe)
//   out: wheel_odom (nav_msgs/Odometry: body twist from the encoders through the
//        calibrated effective geometry of the EKF config, with its covariance),
//        imu/data (sensor_msgs/Imu: gyro yaw rate; orientation = calibrated
//        magnetometer heading), wheel_speeds (sensor_msgs/JointState), mag
//        (sensor_msgs/MagneticField, raw, twin only), ground_truth (nav_msgs/Odometry)
// Parameters: ~plant (twin | model file), ~twin_config, ~ekf_config, ~mission,
// ~sample_time, ~seed, ~command_topic, ~command_timeout.
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/MagneticField.h>

#include <cmath>

#include "core_bridge.h"
#include "ros_util.h"
#include "ugv_ros/PWM_cmd.h"

namespace {

constexpr double kUnusedVariance =
    1e-9;  // 2-D: z / roll / pitch rows (robot_localization two_d_mode)

ugv_bridge::Plant::Config ReadConfig(const ros::NodeHandle& pnh) {
  ugv_bridge::Plant::Config c;
  c.source = ugv_ros::Param<std::string>(pnh, "plant", "twin");
  c.twin_config = ugv_ros::Param<std::string>(pnh, "twin_config", "");
  c.ekf_config = ugv_ros::Param<std::string>(pnh, "ekf_config", "");
  c.mission = ugv_ros::Param<std::string>(pnh, "mission", "real");
  c.sample_time_s = ugv_ros::NumberParam(pnh, "sample_time", 0.0);
  c.seed = ugv_ros::Param<int>(pnh, "seed", 1);
  return c;
}

class PlantNode {
 public:
  PlantNode() : pnh_("~"), plant_(ReadConfig(pnh_)) {
    command_timeout_s_ = ugv_ros::NumberParam(pnh_, "command_timeout", 0.5);
    wheel_pub_ = nh_.advertise<nav_msgs::Odometry>("wheel_odom", 10);
    imu_pub_ = nh_.advertise<sensor_msgs::Imu>("imu/data", 10);
    joint_pub_ = nh_.advertise<sensor_msgs::JointState>("wheel_speeds", 10);
    truth_pub_ = nh_.advertise<nav_msgs::Odometry>("ground_truth", 10);
    mag_pub_ = nh_.advertise<sensor_msgs::MagneticField>("mag", 10);
    cmd_sub_ = nh_.subscribe(ugv_ros::Param<std::string>(pnh_, "command_topic", "SMC_cmd"), 10,
                             &PlantNode::OnCommand, this);
    ROS_INFO("plant_node: %s, Ts %.3f s", plant_.Describe().c_str(), plant_.sample_time_s());
  }

  void Run() {
    ros::Rate rate(1.0 / plant_.sample_time_s());
    while (ros::ok()) {
      ros::spinOnce();
      Step(ros::Time::now());
      rate.sleep();
    }
  }

 private:
  void OnCommand(const ugv_ros::PWM_cmd& c) {
    if (!std::isfinite(c.PWM_left) || !std::isfinite(c.PWM_right)) {
      ROS_WARN_THROTTLE(2.0, "plant_node: non-finite PWM command ignored");
      return;
    }
    pwm_left_ = c.PWM_left;
    pwm_right_ = c.PWM_right;
    command_time_ = ros::Time::now();
  }

  void Step(const ros::Time& now) {
    const bool fresh =
        !command_time_.isZero() && (now - command_time_).toSec() <= command_timeout_s_;
    const ugv_bridge::Plant::Sample s =
        plant_.Step(fresh ? pwm_left_ : 0.0, fresh ? pwm_right_ : 0.0);

    sensor_msgs::JointState js;
    js.header.stamp = now;
    js.name = {"left_sprocket", "right_sprocket"};
    js.velocity = {s.wheel_left_rad_s, s.wheel_right_rad_s};
    joint_pub_.publish(js);

    nav_msgs::Odometry wheel;
    wheel.header.stamp = now;
    wheel.header.frame_id = "odom";
    wheel.child_frame_id = "base_link";
    wheel.pose.pose = ugv_ros::PoseToMsg(s.odom_pose);
    wheel.twist.twist.linear.x = s.odom_v_m_s;
    wheel.twist.twist.angular.z = s.odom_omega_rad_s;
    for (std::size_t k : {1u, 2u, 3u, 4u}) wheel.twist.covariance[7 * k] = kUnusedVariance;
    wheel.twist.covariance[0] = s.odom_twist_cov[0];
    wheel.twist.covariance[5] = s.odom_twist_cov[1];
    wheel.twist.covariance[30] = s.odom_twist_cov[2];
    wheel.twist.covariance[35] = s.odom_twist_cov[3];
    wheel_pub_.publish(wheel);

    sensor_msgs::Imu imu;
    imu.header.stamp = now;
    imu.header.frame_id = "base_link";
    imu.orientation = ugv_ros::YawToQuaternion(s.heading_rad);
    imu.orientation_covariance[0] = imu.orientation_covariance[4] = kUnusedVariance;
    imu.orientation_covariance[8] = s.heading_var;
    imu.angular_velocity.z = s.gyro_rad_s;
    imu.angular_velocity_covariance[0] = imu.angular_velocity_covariance[4] = kUnusedVariance;
    imu.angular_velocity_covariance[8] = s.gyro_var;
    imu.linear_acceleration_covariance[0] = -1.0;  // not provided
    imu_pub_.publish(imu);

    if (s.has_mag) {
      sensor_msgs::MagneticField mag;
      mag.header.stamp = now;
      mag.header.frame_id = "base_link";
      mag.magnetic_field.x = 1e-6 * s.mag_ut[0];  // uT -> T
      mag.magnetic_field.y = 1e-6 * s.mag_ut[1];
      mag.magnetic_field.z = 1e-6 * s.mag_ut[2];
      mag_pub_.publish(mag);
    }

    nav_msgs::Odometry truth;
    truth.header.stamp = now;
    truth.header.frame_id = "odom";
    truth.child_frame_id = "base_link";
    truth.pose.pose = ugv_ros::PoseToMsg(s.truth);
    truth.twist.twist.linear.x = s.truth_v_m_s;
    truth.twist.twist.angular.z = s.truth_omega_rad_s;
    truth_pub_.publish(truth);
  }

  ros::NodeHandle nh_, pnh_;
  ugv_bridge::Plant plant_;
  double pwm_left_ = 0.0, pwm_right_ = 0.0;
  ros::Time command_time_;
  double command_timeout_s_ = 0.5;
  ros::Publisher wheel_pub_, imu_pub_, joint_pub_, truth_pub_, mag_pub_;
  ros::Subscriber cmd_sub_;
};

}  // namespace

int main(int argc, char** argv) {
  return ugv_ros::RunNode("plant_node", argc, argv, [] {
    PlantNode node;
    node.Run();
  });
}
