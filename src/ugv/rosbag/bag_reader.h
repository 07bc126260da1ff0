#pragma once
// The part of the rosbag import that touches ROS: the messages of the chosen topics
// of a bag as plain values. C++17, because ROS 1's generated message headers do not
// build as C++20; bag_import.h turns these values into experiments.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace ugv::rosbag_io {

struct BagTopics {
  std::string pwm, wheels, state, armed;  ///< absolute topic names ("/SMC_cmd")
  bool header_stamps = false;             ///< header stamps instead of the bag's receive times
};

/// One wheel-topic message: (left, right) [rad/s] from a JointState, or (v [m/s],
/// omega [rad/s]) from an Odometry (BagContents::wheels_are_twist).
struct WheelMessage {
  double t_s = 0.0, a = 0.0, b = 0.0;
};
/// One command message, with the firmware state and armed flag last received
/// before it (when the bag has them).
struct CommandMessage {
  double t_s = 0.0, left_us = 0.0, right_us = 0.0;
  std::uint32_t custom_mode = 0;
  bool armed = false;
};

struct BagContents {
  std::vector<WheelMessage> wheels;
  std::vector<CommandMessage> commands;
  bool wheels_are_twist = false;    ///< the wheel topic is nav_msgs/Odometry
  bool has_state = false;           ///< the bag has the state and armed topics
  std::vector<std::string> topics;  ///< the topics read
};

/// A bag that cannot be read, a missing topic, a wrong type, a non-finite value;
/// the message names the bag and the topic.
class BagError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Reads the topics' messages in the bag's order. Throws BagError.
BagContents ReadBag(const std::string& path, const BagTopics& topics);

}  // namespace ugv::rosbag_io
