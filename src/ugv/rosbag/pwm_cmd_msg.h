#pragma once
// The thesis's motor-command message (its ROS nodes' PWM_cmd; ros/msg/PWM_cmd.msg of
// the project's ROS package) as a C++ type that rosbag can read and write without
// the ROS package's generated headers:
//   Header header
//   float64 PWM_left   # [us]
//   float64 PWM_right  # [us]
// ROS identifies a message type by the MD5 of its definition (the field types and
// names, the Header replaced by its own MD5), so a PWM_cmd of any package with these
// fields has this MD5; tests/rosbag checks it against that computation.

#include <ros/message_traits.h>
#include <ros/serialization.h>
#include <std_msgs/Header.h>

namespace ugv::rosmsg {

struct PwmCmd {
  std_msgs::Header header;
  double PWM_left = 0.0;   // NOLINT(readability-identifier-naming): the message's field names
  double PWM_right = 0.0;  // NOLINT(readability-identifier-naming)
};

/// The MD5 text of PWM_cmd: "<MD5 of std_msgs/Header> header\nfloat64 PWM_left\nfloat64 PWM_right".
inline constexpr const char* kPwmCmdMd5 = "d244c7550fdd4a086aad3907ca9c61b3";

}  // namespace ugv::rosmsg

namespace ros::message_traits {
template <>
struct MD5Sum<ugv::rosmsg::PwmCmd> {
  static const char* value() { return ugv::rosmsg::kPwmCmdMd5; }
  static const char* value(const ugv::rosmsg::PwmCmd&) { return value(); }
};
template <>
struct DataType<ugv::rosmsg::PwmCmd> {
  static const char* value() { return "ugv_ros/PWM_cmd"; }
  static const char* value(const ugv::rosmsg::PwmCmd&) { return value(); }
};
template <>
struct Definition<ugv::rosmsg::PwmCmd> {
  static std::string Text() {
    return std::string("Header header\nfloat64 PWM_left   # [us]\nfloat64 PWM_right  # [us]\n\n") +
           "================================================================================\n"
           "MSG: std_msgs/Header\n" +
           Definition<std_msgs::Header>::value();
  }
  static const char* value() {
    static const std::string text = Text();
    return text.c_str();
  }
  static const char* value(const ugv::rosmsg::PwmCmd&) { return value(); }
};
template <>
struct HasHeader<ugv::rosmsg::PwmCmd> : TrueType {};
}  // namespace ros::message_traits

namespace ros::serialization {
template <>
struct Serializer<ugv::rosmsg::PwmCmd> {
  template <typename Stream, typename T>
  inline static void allInOne(Stream& stream, T m) {
    stream.next(m.header);
    stream.next(m.PWM_left);
    stream.next(m.PWM_right);
  }
  ROS_DECLARE_ALLINONE_SERIALIZER
};
}  // namespace ros::serialization
