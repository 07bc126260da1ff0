// apf_node: artificial potential field guidance (thesis §3.2.1, docs/simulation.md) as a
// thin ROS node over ugv::ComputeApf.
//
//   in:  odometry/filtered (nav_msgs/Odometry), goal (geometry_msgs/Pose) when ~goal_source = topic
//   out: APF_output (ugv_ros/APF_cmd, stamped with the odometry stamp),
//        goal (geometry_msgs/Pose, once per APF_output) when ~goal_source = mission
// Parameters: ~mission (built-in name or mission YAML; goal, obstacles, APF and
// stuck-detection parameters), ~goal_source (mission | topic), ~settings (optional: a
// settings YAML of `ugv tune`, whose APF values override the mission's).
#include <geometry_msgs/Pose.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>

#include <vector>

#include "core_bridge.h"
#include "ros_util.h"
#include "ugv_ros/APF_cmd.h"

namespace {

class ApfNode {
 public:
  ApfNode()
      : pnh_("~"),
        mission_name_(ugv_ros::Param<std::string>(pnh_, "mission", "real")),
        guidance_(mission_name_, ugv_ros::Param<std::string>(pnh_, "settings", "")) {
    const ugv_bridge::MissionInfo info = ugv_bridge::LoadMission(mission_name_);
    const std::string source = ugv_ros::Param<std::string>(pnh_, "goal_source", "mission");
    if (source != "mission" && source != "topic")
      throw ugv_bridge::Error(pnh_.getNamespace() +
                              "/goal_source: expected 'mission' or 'topic', got '" + source + "'");
    publish_goal_ = source == "mission";
    apf_pub_ = nh_.advertise<ugv_ros::APF_cmd>("APF_output", 10);
    if (publish_goal_) {
      goal_pub_ = nh_.advertise<geometry_msgs::Pose>("goal", 10);
    } else {
      goal_sub_ = nh_.subscribe("goal", 10, &ApfNode::OnGoal, this);
    }
    odom_sub_ = nh_.subscribe("odometry/filtered", 10, &ApfNode::OnOdometry, this);
    ROS_INFO("apf_node: mission '%s', goal (%.3f, %.3f), %zu obstacles, goal from %s",
             info.name.c_str(), info.goal_x_m, info.goal_y_m, info.obstacles.size(),
             source.c_str());
  }

 private:
  void OnGoal(const geometry_msgs::Pose& g) { guidance_.SetGoal(g.position.x, g.position.y); }

  void OnOdometry(const nav_msgs::Odometry& odom) {
    const ugv_bridge::Guidance::Reference ref =
        guidance_.Compute(ugv_ros::PoseFromMsg(odom.pose.pose), odom.header.stamp.toSec());
    if (ref.stuck)
      ROS_WARN_THROTTLE(5.0, "apf_node: no progress towards the goal (local minimum?)");
    ugv_ros::APF_cmd cmd;
    cmd.header.stamp = odom.header.stamp;
    cmd.header.frame_id = odom.header.frame_id;
    cmd.Vref = ref.v_ref_m_s;
    cmd.Psiref = ref.psi_ref_rad;
    apf_pub_.publish(cmd);
    if (publish_goal_)
      goal_pub_.publish(ugv_ros::PoseToMsg({guidance_.goal_x_m(), guidance_.goal_y_m(), 0.0}));
  }

  ros::NodeHandle nh_, pnh_;
  std::string mission_name_;
  ugv_bridge::Guidance guidance_;
  bool publish_goal_ = true;
  ros::Publisher apf_pub_, goal_pub_;
  ros::Subscriber odom_sub_, goal_sub_;
};

void Body() {
  ApfNode node;
  ros::spin();
}

}  // namespace

int main(int argc, char** argv) { return ugv_ros::RunNode("apf_node", argc, argv, Body); }
