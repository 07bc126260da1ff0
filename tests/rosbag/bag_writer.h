#pragma once
// Writes ROS 1 bags for the import tests with ROS's own bag library (C++17: see
// src/ugv/rosbag/bag_reader.h). Bag times start at kBagStart_s.

#include <cstdint>
#include <string>
#include <vector>

namespace ugv::test {

inline constexpr double kBagStart_s = 1000.0;

struct BagSpec {
  struct Command {
    double t_s, left_us, right_us;
  };
  struct Wheels {
    double t_s, left_rad_s, right_rad_s;
  };
  struct State {
    double t_s;
    std::uint32_t custom_mode;
    bool armed;
  };
  std::vector<Command> commands;  ///< on pwm_topic, as PWM_cmd
  std::vector<Wheels> wheels;     ///< on wheel_topic, as JointState or (odometry) nav_msgs/Odometry
  std::vector<State> states;      ///< on /firmware/state and /firmware/armed
  std::string pwm_topic = "/SMC_cmd", wheel_topic = "/wheel_speeds";
  bool odometry = false;
  double wheel_radius_m = 0.025, track_width_m = 0.18;  ///< for odometry
  bool state_without_armed = false;                     ///< leave /firmware/armed out
  double header_offset_s = 0.0;                         ///< header stamp = bag time + this
};

/// Writes `spec` (times are bag times, all >= kBagStart_s) to `path`.
void WriteBag(const std::string& path, const BagSpec& spec);
/// A bag whose /SMC_cmd carries std_msgs/Float64 instead of PWM_cmd.
void WriteBagWithWrongCommandType(const std::string& path);
/// The MD5 ROS computes for PWM_cmd from its definition (genmsg's rule: the MD5 of
/// "<MD5 of std_msgs/Header> header\nfloat64 PWM_left\nfloat64 PWM_right").
std::string PwmCmdMd5FromDefinition();
/// The MD5 the reader's PWM_cmd type declares.
std::string PwmCmdMd5Declared();

}  // namespace ugv::test
