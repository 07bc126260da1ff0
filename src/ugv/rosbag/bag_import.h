#pragma once
// Identification datasets from a ROS 1 bag (docs/data.md, "From a rosbag"): the
// motor commands and the measured wheel speeds the robot's ROS stack recorded,
// turned into experiments by the same join, resampling, split and roles as the
// firmware's own logs (sysid/firmware_logs.h, ExperimentsFromRecords).
//
// Topics (each can be renamed):
//   commands     PWM_cmd (the thesis's message: Header, float64 PWM_left, float64
//                PWM_right [us]; any package name), default /SMC_cmd
//   wheel speeds sensor_msgs/JointState (velocity [rad/s]; the joints named
//                left/right, else the first two), or nav_msgs/Odometry of the tracks
//                (twist v, omega -> omega_L,R = (v -+ omega B / 2) / r), default /wheel_speeds
//   state        optional: std_msgs/UInt32 firmware state (HEARTBEAT custom_mode)
//                and std_msgs/Bool armed, as the project's MAVLink bridge publishes
//                them, default /firmware/state and /firmware/armed. With them a
//                stretch is armed in SYS_RUN_AUTO or SYS_RUN_MANUAL; without them
//                every command counts as driving (mode "bag").
// Times: the bag's receive times by default (one clock for every topic), or the
// messages' header stamps.

#include <string>

#include "ugv/model/kinematics.h"
#include "ugv/sysid/data/firmware_logs.h"

namespace ugv {

struct RosbagImportOptions {
  FirmwareLogImportOptions import;  ///< sample time, gaps, minimum duration, roles
  std::string pwm_topic = "/SMC_cmd";
  std::string wheel_topic = "/wheel_speeds";
  std::string state_topic = "/firmware/state";
  std::string armed_topic = "/firmware/armed";
  bool header_stamps = false;  ///< the messages' header stamps instead of the bag's times
  /// For nav_msgs/Odometry wheel topics: sprocket radius r and track separation B
  /// (model/kinematics.h; the CLI takes them from the twin parameter file).
  DiffDriveParams geometry{0.025, 0.18};
};

/// Reads the bag; throws InputError naming the bag and the topic (with the
/// topics the bag has) for a missing topic, an unsupported message type or a
/// non-finite value, and the bag for a file that is not a readable bag.
FirmwareLogImport ImportRosbag(const std::string& bag_path, const RosbagImportOptions& options);

/// WriteFirmwareDataset with the import's provenance (the bag, its topics, the options).
void WriteRosbagDataset(const std::string& dir, const FirmwareLogImport& import,
                        const RosbagImportOptions& options, const std::string& bag_path,
                        bool overwrite);

}  // namespace ugv
