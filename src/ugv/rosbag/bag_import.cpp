#include "ugv/rosbag/bag_import.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "ugv/core/error.h"
#include "ugv/core/files.h"
#include "ugv/mavlink/system_mode.h"
#include "ugv/rosbag/bag_reader.h"
#include "ugv/rosbag/bag_records.h"

namespace ugv {
namespace {

// "SMC_cmd" and "/SMC_cmd" name the same topic of a bag.
std::string Absolute(const std::string& topic) {
  return topic.empty() || topic[0] == '/' ? topic : "/" + topic;
}

// A command's mode as the import sees it: "auto", "manual", "" (not driven); "bag"
// when the bag has no firmware state (every command drives).
std::string DrivenMode(const rosbag_io::CommandMessage& c, bool has_state) {
  if (!has_state) return "bag";
  if (!c.armed) return "";
  if (c.custom_mode == mavlink::ToCustomMode(mavlink::SystemMode::kRunAuto)) return "auto";
  if (c.custom_mode == mavlink::ToCustomMode(mavlink::SystemMode::kRunManual)) return "manual";
  return "";
}

}  // namespace

FirmwareLogImport ImportRosbag(const std::string& bag_path, const RosbagImportOptions& o) {
  const DiffDriveParams& g = o.geometry;
  if (!(g.wheel_radius_m > 0.0 && std::isfinite(g.wheel_radius_m)) ||
      !(g.track_width_m > 0.0 && std::isfinite(g.track_width_m)))
    throw InputError(fmt::format("wheel radius {} m and track width {} m must be > 0",
                                 g.wheel_radius_m, g.track_width_m));
  // Any size: the reader bounds each message by its record instead.
  CheckInputFile(bag_path, std::numeric_limits<unsigned long long>::max(), "a ROS 1 bag");
  rosbag_io::CheckBagRecords(bag_path);  // before the library trusts the record lengths
  rosbag_io::BagContents bag;
  try {
    bag = rosbag_io::ReadBag(
        bag_path, {Absolute(o.pwm_topic), Absolute(o.wheel_topic), Absolute(o.state_topic),
                   Absolute(o.armed_topic), o.header_stamps});
  } catch (const rosbag_io::BagError& e) {
    throw InputError(e.what());
  }
  std::vector<WheelSpeedLogRecord> wheels;
  wheels.reserve(bag.wheels.size());
  for (const rosbag_io::WheelMessage& w : bag.wheels) {
    if (!bag.wheels_are_twist) {
      wheels.push_back({w.t_s, w.a, w.b});
      continue;
    }
    const WheelSpeeds s = TwistToWheels(g, {w.a, w.b});
    wheels.push_back({w.t_s, s.left_rad_s, s.right_rad_s});
  }
  std::vector<CommandLogRecord> commands;
  commands.reserve(bag.commands.size());
  for (const rosbag_io::CommandMessage& c : bag.commands)
    commands.push_back({c.t_s, c.left_us, c.right_us, DrivenMode(c, bag.has_state)});
  FirmwareLogImport out = ExperimentsFromRecords(wheels, commands, o.import, bag_path, "rosbag-");
  out.files = bag.topics;
  return out;
}

void WriteRosbagDataset(const std::string& dir, const FirmwareLogImport& import,
                        const RosbagImportOptions& o, const std::string& bag_path, bool overwrite) {
  std::string topics;
  for (const std::string& t : import.files) topics += (topics.empty() ? "" : ", ") + YamlQuoted(t);
  WriteFirmwareDataset(
      dir, import.experiments, o.import.sample_time_s,
      fmt::format("import:\n  generator: ugv import rosbag\n  source: {}\n  topics: [{}]\n"
                  "  times: {}\n  max_gap_s: {}\n  min_duration_s: {}\n  validation_every: {}\n",
                  YamlQuoted(std::filesystem::absolute(bag_path).string()), topics,
                  o.header_stamps ? "header" : "bag", o.import.max_gap_s, o.import.min_duration_s,
                  o.import.validation_every),
      overwrite);
}

}  // namespace ugv
