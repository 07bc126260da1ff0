// ekf_node: the project's EKF (docs/navigation.md, src/ugv/navigation/ekf.h) as a ROS
// node, in the role robot_localization's ekf_localization_node had on the
// thesis's robot.
//
//   in:  wheel_odom (nav_msgs/Odometry: body twist v, omega and its covariance),
//        imu/data (sensor_msgs/Imu: angular_velocity.z = gyro; orientation yaw =
//        calibrated magnetometer heading unless orientation_covariance[0] == -1)
//   out: odometry/filtered (nav_msgs/Odometry, pose in ~world_frame, twist in
//        ~base_frame, 6x6 covariances), published after each wheel odometry message,
//        and the same pose as the TF transform ~world_frame -> ~base_frame
//        (odom -> base_link; tf2_ros, same stamp) unless ~publish_tf is false
// Parameters: ~config (EKF YAML, default config/ekf.yaml), ~mission (start
// pose) or ~x0, ~y0, ~psi0, ~use_heading, ~use_gyro, ~world_frame, ~base_frame,
// ~publish_tf (true).
// Each message predicts the filter to its stamp first; a message stamped before
// the filter time is applied at the filter time and counted.
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/Imu.h>
#include <tf2_ros/transform_broadcaster.h>

#include "core_bridge.h"
#include "ros_util.h"

namespace {

class EkfNode {
 public:
  EkfNode() : pnh_("~"), ekf_(ugv_ros::Param<std::string>(pnh_, "config", "")) {
    if (pnh_.hasParam("mission"))
      start_ = ugv_bridge::LoadMission(ugv_ros::Param<std::string>(pnh_, "mission", "")).start;
    start_.x_m = ugv_ros::NumberParam(pnh_, "x0", start_.x_m);
    start_.y_m = ugv_ros::NumberParam(pnh_, "y0", start_.y_m);
    start_.psi_rad = ugv_ros::NumberParam(pnh_, "psi0", start_.psi_rad);
    use_heading_ = ugv_ros::Param<bool>(pnh_, "use_heading", true);
    use_gyro_ = ugv_ros::Param<bool>(pnh_, "use_gyro", true);
    world_frame_ = ugv_ros::Param<std::string>(pnh_, "world_frame", "odom");
    base_frame_ = ugv_ros::Param<std::string>(pnh_, "base_frame", "base_link");
    publish_tf_ = ugv_ros::Param<bool>(pnh_, "publish_tf", true);
    pub_ = nh_.advertise<nav_msgs::Odometry>("odometry/filtered", 10);
    wheel_sub_ = nh_.subscribe("wheel_odom", 20, &EkfNode::OnWheels, this);
    imu_sub_ = nh_.subscribe("imu/data", 20, &EkfNode::OnImu, this);
    ROS_INFO("ekf_node: start (%.3f, %.3f, %.3f), heading %s, gyro %s, tf %s", start_.x_m,
             start_.y_m, start_.psi_rad, use_heading_ ? "on" : "off", use_gyro_ ? "on" : "off",
             publish_tf_ ? (world_frame_ + " -> " + base_frame_).c_str() : "off");
  }

 private:
  /// The filter starts at the first message's stamp (ROS time is not zero-based).
  void Advance(const ros::Time& stamp) {
    if (!started_) {
      ekf_.Reset(start_, stamp.toSec());
      started_ = true;
    }
    ekf_.PredictTo(stamp.toSec());
  }

  void OnWheels(const nav_msgs::Odometry& m) {
    Advance(m.header.stamp);
    const auto& c = m.twist.covariance;
    Report("wheel odometry", ekf_.CorrectTwist(m.twist.twist.linear.x, m.twist.twist.angular.z,
                                               {c[0], c[5], c[30], c[35]}));
    const ugv_bridge::Filter::Estimate e = ekf_.Output();
    nav_msgs::Odometry out;
    out.header.stamp = m.header.stamp;
    out.header.frame_id = world_frame_;
    out.child_frame_id = base_frame_;
    out.pose.pose = ugv_ros::PoseToMsg(e.pose);
    out.twist.twist.linear.x = e.v_m_s;
    out.twist.twist.angular.z = e.omega_rad_s;
    for (std::size_t i = 0; i < 36; ++i) {
      out.pose.covariance[i] = e.pose_covariance[i];
      out.twist.covariance[i] = e.twist_covariance[i];
    }
    pub_.publish(out);
    if (publish_tf_) {
      geometry_msgs::TransformStamped tf;
      tf.header = out.header;
      tf.child_frame_id = base_frame_;
      tf.transform.translation.x = out.pose.pose.position.x;
      tf.transform.translation.y = out.pose.pose.position.y;
      tf.transform.translation.z = out.pose.pose.position.z;
      tf.transform.rotation = out.pose.pose.orientation;
      tf_.sendTransform(tf);
    }
  }

  void OnImu(const sensor_msgs::Imu& m) {
    Advance(m.header.stamp);
    if (use_gyro_ && m.angular_velocity_covariance[0] != -1.0)
      Report("gyro", ekf_.CorrectGyro(m.angular_velocity.z, m.angular_velocity_covariance[8]));
    if (use_heading_ && m.orientation_covariance[0] != -1.0)
      Report("heading", ekf_.CorrectHeading(ugv_ros::QuaternionToYaw(m.orientation),
                                            m.orientation_covariance[8]));
  }

  void Report(const char* what, const std::string& status) {
    if (status != "accepted")
      ROS_WARN_THROTTLE(2.0, "ekf_node: %s measurement %s; totals: %s", what, status.c_str(),
                        ekf_.StatsLine().c_str());
  }

  ros::NodeHandle nh_, pnh_;
  ugv_bridge::Filter ekf_;
  ugv_bridge::Pose start_;
  bool started_ = false, use_heading_ = true, use_gyro_ = true, publish_tf_ = true;
  std::string world_frame_, base_frame_;
  ros::Publisher pub_;
  tf2_ros::TransformBroadcaster tf_;
  ros::Subscriber wheel_sub_, imu_sub_;
};

}  // namespace

int main(int argc, char** argv) {
  return ugv_ros::RunNode("ekf_node", argc, argv, [] {
    EkfNode node;
    ros::spin();
  });
}
