// apf_node: artificial potential field guidance (thesis §3.2.1, docs/simulation.md) as a
// thin ROS node over ugv::ComputeApf.
//
//   in:  odometry/filtered (nav_msgs/Odometry), goal (geometry_msgs/Pose) when ~goal_source = topic
//   out: APF_output (ugv_ros/APF_cmd, stamped with the odometry stamp),
//        goal (geometry_msgs/Pose, once per APF_output) when ~goal_source = mission
//        with the global planner: map (nav_msgs/OccupancyGrid, latched, when the mission
//        has a map) and plan (nav_msgs/Path, latched, published again on every replan),
//        both in ~frame_id
// Parameters: ~mission (built-in name or mission YAML; goal, obstacles, APF and
// stuck-detection parameters), ~goal_source (mission | topic), ~settings (optional: a
// settings YAML of `ugv tune`, whose APF values override the mission's), ~map (a
// map_server YAML; "" the mission's map: key), ~planner (grid | none; "" the mission's
// planner: key), ~frame_id (odom: the world frame of the estimate). With the planner the
// APF attracts to the carrot on the plan (core_bridge.h, Guidance).
#include <geometry_msgs/Pose.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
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
        guidance_(mission_name_, ugv_ros::Param<std::string>(pnh_, "settings", ""),
                  ugv_ros::Param<std::string>(pnh_, "map", ""),
                  ugv_ros::Param<std::string>(pnh_, "planner", "")),
        frame_id_(ugv_ros::Param<std::string>(pnh_, "frame_id", "odom")) {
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
    if (guidance_.planner()) {
      ugv_bridge::GridMap map;
      if (guidance_.Map(&map)) {
        map_pub_ = nh_.advertise<nav_msgs::OccupancyGrid>("map", 1, /*latch=*/true);
        map_pub_.publish(MapMsg(map));
      }
      plan_pub_ = nh_.advertise<nav_msgs::Path>("plan", 1, /*latch=*/true);
      PublishPlan();
    }
    odom_sub_ = nh_.subscribe("odometry/filtered", 10, &ApfNode::OnOdometry, this);
    ROS_INFO("apf_node: mission '%s', goal (%.3f, %.3f), %zu obstacles, goal from %s",
             info.name.c_str(), info.goal_x_m, info.goal_y_m, info.obstacles.size(),
             source.c_str());
  }

 private:
  void OnGoal(const geometry_msgs::Pose& g) { guidance_.SetGoal(g.position.x, g.position.y); }

  nav_msgs::OccupancyGrid MapMsg(const ugv_bridge::GridMap& map) const {
    nav_msgs::OccupancyGrid m;
    m.header.stamp = ros::Time::now();
    m.header.frame_id = frame_id_;
    m.info.map_load_time = m.header.stamp;
    m.info.resolution = static_cast<float>(map.resolution_m);
    m.info.width = static_cast<std::uint32_t>(map.width);
    m.info.height = static_cast<std::uint32_t>(map.height);
    m.info.origin = ugv_ros::PoseToMsg(map.origin);
    m.data.assign(map.data.begin(), map.data.end());
    return m;
  }

  void PublishPlan() {
    plans_ = guidance_.plans();
    nav_msgs::Path path;
    path.header.stamp = ros::Time::now();
    path.header.frame_id = frame_id_;
    const std::vector<ugv_bridge::PathPoint> points = guidance_.Plan();
    for (std::size_t i = 0; i < points.size(); ++i) {
      geometry_msgs::PoseStamped p;
      p.header = path.header;
      p.pose.position.x = points[i].x_m;
      p.pose.position.y = points[i].y_m;
      // Each pose faces the next point (the last one the previous direction).
      const std::size_t a = i + 1 < points.size() ? i : (i > 0 ? i - 1 : i);
      const std::size_t b = std::min(a + 1, points.size() - 1);
      p.pose.orientation = ugv_ros::YawToQuaternion(
          std::atan2(points[b].y_m - points[a].y_m, points[b].x_m - points[a].x_m));
      path.poses.push_back(p);
    }
    plan_pub_.publish(path);
    ROS_INFO("apf_node: plan %d: %zu points", plans_, points.size());
  }

  void OnOdometry(const nav_msgs::Odometry& odom) {
    const ugv_bridge::Guidance::Reference ref =
        guidance_.Compute(ugv_ros::PoseFromMsg(odom.pose.pose), odom.header.stamp.toSec());
    if (ref.stuck && ref.stop_text.empty())
      ROS_WARN_THROTTLE(5.0, "apf_node: no progress towards the goal (local minimum?)");
    else if (ref.stuck)
      ROS_WARN_THROTTLE(5.0, "apf_node: stopped: %s", ref.stop_text.c_str());
    if (guidance_.planner() && guidance_.plans() != plans_) PublishPlan();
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
  std::string frame_id_;
  bool publish_goal_ = true;
  int plans_ = 0;
  ros::Publisher apf_pub_, goal_pub_, map_pub_, plan_pub_;
  ros::Subscriber odom_sub_, goal_sub_;
};

void Body() {
  ApfNode node;
  ros::spin();
}

}  // namespace

int main(int argc, char** argv) { return ugv_ros::RunNode("apf_node", argc, argv, Body); }
