// apf_node's map and plan (map_plan.test): with the maze map (data/maps/maze.yaml: 160 x 120
// cells of 0.05 m, origin (-1, -1); walls at x = 1, 3 and 5; a block of unknown cells at
// x in [3.5, 4.5], y in [2, 3]; scripts/make-maze-map.py) and the maze mission
//  - /map is a latched nav_msgs/OccupancyGrid in odom with the map's size, resolution and
//    origin, its walls occupied (100), the start free (0), the block unknown (-1);
//  - /plan is a latched nav_msgs/Path in odom from the start to the goal that keeps the
//    robot's collision radius (0.16 m) from every occupied cell;
//  - an estimate more than 1 m off the path makes the node plan again from there, and the
//    new plan is published on /plan.
#include <gtest/gtest.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>

#include <cmath>
#include <mutex>
#include <vector>

#include "ros_util.h"
#include "test_util.h"

namespace {

constexpr double kResolution = 0.05;
constexpr double kCollisionRadius = 0.16;

struct Observed {
  std::mutex mu;
  std::vector<nav_msgs::OccupancyGrid> maps;
  std::vector<nav_msgs::Path> plans;
};
Observed* g = nullptr;

int Cell(const nav_msgs::OccupancyGrid& m, double x, double y) {
  const int i = static_cast<int>(std::floor((x - m.info.origin.position.x) / m.info.resolution));
  const int j = static_cast<int>(std::floor((y - m.info.origin.position.y) / m.info.resolution));
  if (i < 0 || j < 0 || i >= static_cast<int>(m.info.width) || j >= static_cast<int>(m.info.height))
    return 100;  // outside: not a place to be
  return m.data[static_cast<std::size_t>(j) * m.info.width + static_cast<std::size_t>(i)];
}

// The least distance from (x, y) to the centre of an occupied cell, less half a cell.
double Clearance(const nav_msgs::OccupancyGrid& m, double x, double y) {
  double best = 1e9;
  for (unsigned j = 0; j < m.info.height; ++j)
    for (unsigned i = 0; i < m.info.width; ++i) {
      if (m.data[j * m.info.width + i] != 100) continue;
      const double cx = m.info.origin.position.x + (i + 0.5) * m.info.resolution;
      const double cy = m.info.origin.position.y + (j + 0.5) * m.info.resolution;
      best = std::min(best, std::hypot(x - cx, y - cy) - 0.5 * m.info.resolution);
    }
  return best;
}

nav_msgs::OccupancyGrid WaitForMap() {
  EXPECT_TRUE(ugv_ros::test::WaitFor(
      [] {
        std::lock_guard<std::mutex> l(g->mu);
        return !g->maps.empty() && !g->plans.empty();
      },
      20.0));
  std::lock_guard<std::mutex> l(g->mu);
  return g->maps.empty() ? nav_msgs::OccupancyGrid() : g->maps.back();
}

TEST(MapPlan, TheMapIsTheMapFileInTheWorldFrame) {
  const nav_msgs::OccupancyGrid m = WaitForMap();
  EXPECT_EQ(m.header.frame_id, "odom");
  EXPECT_EQ(m.info.width, 160u);
  EXPECT_EQ(m.info.height, 120u);
  EXPECT_NEAR(m.info.resolution, kResolution, 1e-7);  // a float32 field
  EXPECT_DOUBLE_EQ(m.info.origin.position.x, -1.0);
  EXPECT_DOUBLE_EQ(m.info.origin.position.y, -1.0);
  EXPECT_NEAR(ugv_ros::QuaternionToYaw(m.info.origin.orientation), 0.0, 1e-12);
  ASSERT_EQ(m.data.size(), 160u * 120u);
  EXPECT_EQ(Cell(m, -0.975, -0.975), 100);  // the outer wall's corner, cell (0, 0)
  EXPECT_EQ(Cell(m, 1.0, 0.0), 100);        // wall A
  EXPECT_EQ(Cell(m, 3.0, 2.0), 100);        // wall B
  EXPECT_EQ(Cell(m, 5.0, 0.0), 100);        // wall C
  EXPECT_EQ(Cell(m, 0.0, 0.0), 0);          // the start
  EXPECT_EQ(Cell(m, 6.0, 0.0), 0);          // the goal
  EXPECT_EQ(Cell(m, 4.0, 2.5), -1);         // the unknown block
  EXPECT_EQ(Cell(m, 1.0, 4.2), 0);          // the way over wall A
}

TEST(MapPlan, ThePlanGoesFromTheStartToTheGoalClearOfTheWalls) {
  const nav_msgs::OccupancyGrid m = WaitForMap();
  nav_msgs::Path p;
  {
    std::lock_guard<std::mutex> l(g->mu);
    ASSERT_FALSE(g->plans.empty());
    p = g->plans.front();
  }
  EXPECT_EQ(p.header.frame_id, "odom");
  ASSERT_GE(p.poses.size(), 10u);
  const auto& first = p.poses.front().pose.position;
  const auto& last = p.poses.back().pose.position;
  EXPECT_LT(std::hypot(first.x - 0.0, first.y - 0.0), 0.1);
  EXPECT_LT(std::hypot(last.x - 6.0, last.y - 0.0), 0.1);
  double length = 0.0, least = 1e9;
  for (std::size_t k = 0; k < p.poses.size(); ++k) {
    const auto& q = p.poses[k].pose.position;
    least = std::min(least, Clearance(m, q.x, q.y));
    if (k > 0)
      length +=
          std::hypot(q.x - p.poses[k - 1].pose.position.x, q.y - p.poses[k - 1].pose.position.y);
  }
  EXPECT_GT(least, kCollisionRadius);
  // Over walls A and C and under wall B: far longer than the straight 6 m.
  EXPECT_GT(length, 15.0);
  EXPECT_LT(length, 25.0);
}

TEST(MapPlan, AnEstimateFarOffThePathIsPlannedAgainFromThere) {
  WaitForMap();
  ros::NodeHandle nh;
  ros::Publisher odom = nh.advertise<nav_msgs::Odometry>("odometry/filtered", 10);
  ASSERT_TRUE(ugv_ros::test::WaitFor([&] { return odom.getNumSubscribers() > 0; }, 10.0));
  std::size_t before = 0;
  {
    std::lock_guard<std::mutex> l(g->mu);
    before = g->plans.size();
  }
  // Between walls A and B, 1.5 m from the path (which crosses at y ~ 1 to 4 there).
  const ugv_bridge::Pose far{2.0, -0.5, 0.0};
  for (int k = 0; k < 5; ++k) {
    nav_msgs::Odometry o;
    o.header.stamp = ros::Time::now();
    o.header.frame_id = "odom";
    o.pose.pose = ugv_ros::PoseToMsg(far);
    odom.publish(o);
    ros::WallDuration(0.1).sleep();
  }
  ASSERT_TRUE(ugv_ros::test::WaitFor(
      [&] {
        std::lock_guard<std::mutex> l(g->mu);
        return g->plans.size() > before;
      },
      10.0));
  nav_msgs::Path p;
  {
    std::lock_guard<std::mutex> l(g->mu);
    p = g->plans.back();
  }
  ASSERT_FALSE(p.poses.empty());
  EXPECT_LT(std::hypot(p.poses.front().pose.position.x - far.x_m,
                       p.poses.front().pose.position.y - far.y_m),
            0.1);
  EXPECT_LT(std::hypot(p.poses.back().pose.position.x - 6.0, p.poses.back().pose.position.y), 0.1);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "map_plan_test");
  ros::NodeHandle nh;
  Observed seen;
  g = &seen;
  ros::Subscriber map_sub = nh.subscribe<nav_msgs::OccupancyGrid>(
      "map", 10, [&seen](const nav_msgs::OccupancyGrid::ConstPtr& m) {
        std::lock_guard<std::mutex> l(seen.mu);
        seen.maps.push_back(*m);
      });
  ros::Subscriber plan_sub =
      nh.subscribe<nav_msgs::Path>("plan", 10, [&seen](const nav_msgs::Path::ConstPtr& m) {
        std::lock_guard<std::mutex> l(seen.mu);
        seen.plans.push_back(*m);
      });
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const int rc = RUN_ALL_TESTS();
  spinner.stop();
  return rc;
}
