#include "bag_writer.h"

#include <nav_msgs/Odometry.h>
#include <openssl/evp.h>
#include <rosbag/bag.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Bool.h>
#include <std_msgs/Float64.h>
#include <std_msgs/UInt32.h>

#include <cstdio>

#include "ugv/rosbag/pwm_cmd_msg.h"

namespace ugv::test {

void WriteBag(const std::string& path, const BagSpec& spec) {
  rosbag::Bag bag(path, rosbag::bagmode::Write);
  // Messages go in in time order, as a recorder writes them.
  std::size_t c = 0, w = 0, s = 0;
  auto next_time = [&](std::size_t i, const auto& v) { return i < v.size() ? v[i].t_s : 1e300; };
  for (;;) {
    const double tc = next_time(c, spec.commands), tw = next_time(w, spec.wheels),
                 ts = next_time(s, spec.states);
    if (tc == 1e300 && tw == 1e300 && ts == 1e300) break;
    if (ts <= tc && ts <= tw) {
      const auto& x = spec.states[s++];
      std_msgs::UInt32 mode;
      mode.data = x.custom_mode;
      bag.write("/firmware/state", ros::Time(x.t_s), mode);
      if (!spec.state_without_armed) {
        std_msgs::Bool armed;
        armed.data = x.armed;
        bag.write("/firmware/armed", ros::Time(x.t_s), armed);
      }
    } else if (tc <= tw) {
      const auto& x = spec.commands[c++];
      rosmsg::PwmCmd m;
      m.header.stamp = ros::Time(x.t_s + spec.header_offset_s);
      m.PWM_left = x.left_us;
      m.PWM_right = x.right_us;
      bag.write(spec.pwm_topic, ros::Time(x.t_s), m);
    } else {
      const auto& x = spec.wheels[w++];
      const ros::Time stamp(x.t_s + spec.header_offset_s);
      if (spec.odometry) {
        nav_msgs::Odometry o;
        o.header.stamp = stamp;
        o.twist.twist.linear.x = spec.wheel_radius_m * (x.left_rad_s + x.right_rad_s) / 2.0;
        o.twist.twist.angular.z =
            spec.wheel_radius_m * (x.right_rad_s - x.left_rad_s) / spec.track_width_m;
        bag.write(spec.wheel_topic, ros::Time(x.t_s), o);
      } else {
        sensor_msgs::JointState js;
        js.header.stamp = stamp;
        // The MAVLink bridge's order; the reader goes by the names.
        js.name = {"right_sprocket", "left_sprocket"};
        js.velocity = {x.right_rad_s, x.left_rad_s};
        bag.write(spec.wheel_topic, ros::Time(x.t_s), js);
      }
    }
  }
  bag.close();
}

void WriteBagWithWrongCommandType(const std::string& path) {
  rosbag::Bag bag(path, rosbag::bagmode::Write);
  std_msgs::Float64 x;
  x.data = 1.0;
  bag.write("/SMC_cmd", ros::Time(kBagStart_s), x);
  sensor_msgs::JointState js;
  js.velocity = {0.0, 0.0};
  bag.write("/wheel_speeds", ros::Time(kBagStart_s), js);
  bag.close();
}

std::string PwmCmdMd5FromDefinition() {
  const std::string text = std::string(ros::message_traits::MD5Sum<std_msgs::Header>::value()) +
                           " header\nfloat64 PWM_left\nfloat64 PWM_right";
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  EVP_Digest(text.data(), text.size(), digest, &n, EVP_md5(), nullptr);
  std::string hex;
  for (unsigned int i = 0; i < n; ++i) {
    char b[3];
    std::snprintf(b, sizeof b, "%02x", digest[i]);
    hex += b;
  }
  return hex;
}

std::string PwmCmdMd5Declared() { return ros::message_traits::MD5Sum<rosmsg::PwmCmd>::value(); }

}  // namespace ugv::test
