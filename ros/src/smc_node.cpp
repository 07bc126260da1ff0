// smc_node: the controller node with the thesis's interface (Appendix A), a
// thin wrapper over ugv::Controller (through core_bridge.h) (smc | smc-listing | pid, ~controller).
//
//   in:  APF_output (ugv_ros/APF_cmd), odometry/filtered (nav_msgs/Odometry),
//        goal (geometry_msgs/Pose, headerless), synchronised by
//        message_filters' ApproximateTime policy, queue 10, slop 0.5 s
//   out: SMC_cmd (ugv_ros/PWM_cmd, stamped with the odometry stamp)
//
// Headerless /goal: C++ message_filters has no allow_headerless; like rospy's
// ApproximateTimeSynchronizer(allow_headerless=True) the node stamps each goal
// with its arrival time and feeds it to the synchroniser as PoseStamped. The
// listing receives the goal but never uses it; here ~stop_at_goal (default
// true) sends zero PWM once the odometry is within ~goal_tolerance of it.
#include <geometry_msgs/Pose.h>
#include <geometry_msgs/PoseStamped.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/synchronizer.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>

#include <boost/bind/bind.hpp>
#include <cmath>
#include <map>
#include <memory>

#include "core_bridge.h"
#include "ros_util.h"
#include "ugv_ros/APF_cmd.h"
#include "ugv_ros/PWM_cmd.h"

namespace {

using Policy = message_filters::sync_policies::ApproximateTime<ugv_ros::APF_cmd, nav_msgs::Odometry,
                                                               geometry_msgs::PoseStamped>;

class SmcNode {
 public:
  SmcNode() : pnh_("~") {
    std::string name = ugv_ros::Param<std::string>(pnh_, "controller", "smc");
    const double ts = ugv_ros::NumberParam(pnh_, "sample_time", 0.1);
    std::map<std::string, double> settings;
    std::string settings_file;
    if (pnh_.hasParam("settings") && pnh_.getParam("settings", settings_file)) {
      // A settings file of `ugv tune`: its controller unless ~controller names one.
      const ugv_bridge::SettingsFile f = ugv_bridge::LoadSettingsFile(settings_file);
      if (!pnh_.hasParam("controller"))
        name = f.controller;
      else if (name != f.controller)
        throw ugv_bridge::Error(pnh_.getNamespace() + "/settings: " + settings_file +
                                " is for controller '" + f.controller + "', ~controller is '" +
                                name + "'");
      settings = f.controller_settings;
    } else if (pnh_.hasParam("settings") && !pnh_.getParam("settings", settings)) {
      throw ugv_bridge::Error(
          pnh_.getNamespace() +
          "/settings: expected a dictionary of numbers or a settings file (ugv tune)");
    }
    controller_ = std::make_unique<ugv_bridge::Controller>(name, settings, ts);
    stop_at_goal_ = ugv_ros::Param<bool>(pnh_, "stop_at_goal", true);
    goal_tolerance_m_ = ugv_ros::NumberParam(pnh_, "goal_tolerance", 0.1);
    const int queue = ugv_ros::Param<int>(pnh_, "queue_size", 10);
    const double slop = ugv_ros::NumberParam(pnh_, "slop", 0.5);

    pub_ = nh_.advertise<ugv_ros::PWM_cmd>("SMC_cmd", 10);
    apf_sub_.subscribe(nh_, "APF_output", static_cast<std::uint32_t>(queue));
    odom_sub_.subscribe(nh_, "odometry/filtered", static_cast<std::uint32_t>(queue));
    sync_ = std::make_unique<message_filters::Synchronizer<Policy>>(
        Policy(static_cast<std::uint32_t>(queue)), apf_sub_, odom_sub_);
    sync_->getPolicy()->setMaxIntervalDuration(ros::Duration(slop));
    sync_->registerCallback(boost::bind(&SmcNode::OnSet, this, boost::placeholders::_1,
                                        boost::placeholders::_2, boost::placeholders::_3));
    goal_sub_ = nh_.subscribe("goal", static_cast<std::uint32_t>(queue), &SmcNode::OnGoal, this);
    ROS_INFO("smc_node: controller '%s', Ts %.3f s, slop %.2f s", controller_->name().c_str(), ts,
             slop);
  }

 private:
  void OnGoal(const geometry_msgs::Pose::ConstPtr& goal) {
    auto stamped = boost::make_shared<geometry_msgs::PoseStamped>();
    stamped->header.stamp = ros::Time::now();  // allow_headerless: the arrival time
    stamped->pose = *goal;
    sync_->add<2>(stamped);
  }

  void OnSet(const ugv_ros::APF_cmd::ConstPtr& apf, const nav_msgs::Odometry::ConstPtr& odom,
             const geometry_msgs::PoseStamped::ConstPtr& goal) {
    ugv_ros::PWM_cmd cmd;
    cmd.header.stamp = odom->header.stamp;
    const double dx = odom->pose.pose.position.x - goal->pose.position.x;
    const double dy = odom->pose.pose.position.y - goal->pose.position.y;
    if (stop_at_goal_ && std::hypot(dx, dy) <= goal_tolerance_m_) {
      if (!at_goal_) ROS_INFO("smc_node: goal reached, motors stopped");
      at_goal_ = true;
      cmd.PWM_left = cmd.PWM_right = 0.0;
    } else {
      at_goal_ = false;
      // Thesis listing: v = twist.linear.x, omega_r = twist.angular.z (body frame,
      // child_frame_id), pose and yaw from the pose.
      ugv_bridge::Controller::Input in;
      in.pose = ugv_ros::PoseFromMsg(odom->pose.pose);
      in.v_m_s = odom->twist.twist.linear.x;
      in.omega_rad_s = odom->twist.twist.angular.z;
      const double c = std::cos(in.pose.psi_rad), s = std::sin(in.pose.psi_rad);
      in.vx_world_m_s = c * odom->twist.twist.linear.x - s * odom->twist.twist.linear.y;
      in.vy_world_m_s = s * odom->twist.twist.linear.x + c * odom->twist.twist.linear.y;
      in.v_ref_m_s = apf->Vref;
      in.psi_ref_rad = apf->Psiref;
      const ugv_bridge::Controller::Output out = controller_->Compute(in);
      if (!out.implausible.empty())
        ROS_WARN_THROTTLE(1.0, "smc_node: %s: motors stopped", out.implausible.c_str());
      cmd.PWM_left = out.pwm_left_us;
      cmd.PWM_right = out.pwm_right_us;
    }
    pub_.publish(cmd);
  }

  ros::NodeHandle nh_, pnh_;
  std::unique_ptr<ugv_bridge::Controller> controller_;
  bool stop_at_goal_ = true, at_goal_ = false;
  double goal_tolerance_m_ = 0.1;
  ros::Publisher pub_;
  message_filters::Subscriber<ugv_ros::APF_cmd> apf_sub_;
  message_filters::Subscriber<nav_msgs::Odometry> odom_sub_;
  std::unique_ptr<message_filters::Synchronizer<Policy>> sync_;
  ros::Subscriber goal_sub_;
};

void Body() {
  SmcNode node;
  ros::spin();
}

}  // namespace

int main(int argc, char** argv) { return ugv_ros::RunNode("smc_node", argc, argv, Body); }
