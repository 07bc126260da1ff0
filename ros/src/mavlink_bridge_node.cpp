// mavlink_bridge_node: the deployed firmware (build/bin/ugv-firmware on the
// twin, or the robot) over MAVLink v2 / UDP <-> the ROS topics of the GNC
// nodes, in place of plant_node. The MAVLink side is firmware_link.h (C++20
// core code behind a plain-value seam); this file is ROS only.
//
//   in:  SMC_cmd (ugv_ros/PWM_cmd; ~command_topic), forwarded at once as
//        SET_ACTUATOR_CONTROL_TARGET (controls = PWM / 20000) while in auto mode
//   out: wheel_odom (nav_msgs/Odometry: twist from the WHEEL_DISTANCE deltas,
//        omega = delta d / delta t / r, through the EKF config's effective
//        geometry, with its covariance; every ~odom_period),
//        imu/data (sensor_msgs/Imu: HIGHRES_IMU gyro; orientation yaw = the
//        firmware's calibrated heading (UGV_MAG_HEADING) in the mission frame,
//        orientation_covariance[0] = -1 when uncalibrated; with wheel_odom),
//        wheel_speeds (sensor_msgs/JointState), mag (sensor_msgs/MagneticField, raw),
//        ground_truth (nav_msgs/Odometry from UGV_TRUTH, in the mission frame; twin only),
//        firmware/state (std_msgs/UInt32: HEARTBEAT custom_mode), firmware/armed
//        (std_msgs/Bool), firmware/status (std_msgs/String: STATUSTEXT)
//   Stamps: the firmware's time since boot moved onto ROS time by one offset
//   (set at the first sample, re-set when they drift apart by > 0.5 s), so
//   messages from one firmware sample share a stamp.
//
// Start (the firmware client's sequence): wait for the firmware's HEARTBEAT ->
// magnetometer calibration (COMMAND_LONG 241, param2 = 1) when UGV_MAG_HEADING
// reports uncalibrated, wait for it -> settle -> arm (400) -> the mission frame is
// anchored at the pose of this moment -> auto mode (176, custom_mode 3) -> topics flow.
// Shutdown (SIGINT/SIGTERM, or ROS shutdown): PWM 0, safe mode (custom_mode 2), disarm.
// HEARTBEAT at 1 Hz throughout; while driving, a keep-alive PWM frame holds
// the firmware's 0.5 s link-loss failsafe off (firmware_link.h).
//
// Parameters: ~udp_local (127.0.0.1:14550), ~udp_remote (127.0.0.1:14556),
// ~signing_key_file, ~require_signing, ~mission or ~x0 ~y0 ~psi0 (start pose),
// ~psi_north (rad; default: taken from the heading at the start), ~twin_config
// or ~wheel_radius, ~ekf_config, ~odom_period (0.1 s), ~command_topic,
// ~command_timeout (0.5 s), ~keepalive_period (0.2 s), ~connect_timeout (30 s),
// ~calibration_timeout (60 s), ~settle_time (1 s), ~truth_frame (mission | firmware).
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/MagneticField.h>
#include <std_msgs/Bool.h>
#include <std_msgs/String.h>
#include <std_msgs/UInt32.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <mutex>

#include "core_bridge.h"
#include "firmware_link.h"
#include "ros_util.h"
#include "ugv/client/wheel_speed.h"
#include "ugv_ros/PWM_cmd.h"

namespace {

constexpr double kUnusedVariance = 1e-9;  // 2-D: z / roll / pitch rows, as plant_node

using ugv_ros::Stopping;

ugv_bridge::FirmwareLinkConfig ReadLinkConfig(const ros::NodeHandle& pnh) {
  ugv_bridge::FirmwareLinkConfig c;
  c.udp_local = ugv_ros::Param<std::string>(pnh, "udp_local", c.udp_local);
  c.udp_remote = ugv_ros::Param<std::string>(pnh, "udp_remote", c.udp_remote);
  c.signing_key_file = ugv_ros::Param<std::string>(pnh, "signing_key_file", "");
  c.require_signing = ugv_ros::Param<bool>(pnh, "require_signing", false);
  c.command_timeout_s = ugv_ros::NumberParam(pnh, "command_timeout", c.command_timeout_s);
  c.keepalive_period_s = ugv_ros::NumberParam(pnh, "keepalive_period", c.keepalive_period_s);
  c.stop = &ugv_ros::g_stop_requested;
  return c;
}

ugv_bridge::Pose ReadStart(const ros::NodeHandle& pnh) {
  ugv_bridge::Pose start;
  if (pnh.hasParam("mission"))
    start = ugv_bridge::LoadMission(ugv_ros::Param<std::string>(pnh, "mission", "")).start;
  start.x_m = ugv_ros::NumberParam(pnh, "x0", start.x_m);
  start.y_m = ugv_ros::NumberParam(pnh, "y0", start.y_m);
  start.psi_rad = ugv_ros::NumberParam(pnh, "psi0", start.psi_rad);
  return start;
}

/// Wheel speeds over ~odom_period from WHEEL_DISTANCE, with ~wheel_radius or the twin's.
ugv::client::WheelSpeedEstimator MakeSpeedEstimator(const ros::NodeHandle& pnh) {
  const double radius =
      pnh.hasParam("wheel_radius")
          ? ugv_ros::NumberParam(pnh, "wheel_radius", 0.025)
          : ugv_bridge::TwinWheelRadius(ugv_ros::Param<std::string>(pnh, "twin_config", ""));
  try {
    return ugv::client::WheelSpeedEstimator(radius, ugv_ros::NumberParam(pnh, "odom_period", 0.1));
  } catch (const std::invalid_argument& e) {
    throw ugv_bridge::Error(pnh.getNamespace() + ": " + e.what());
  }
}

std::optional<double> ReadNorth(const ros::NodeHandle& pnh) {
  if (!pnh.hasParam("psi_north")) return std::nullopt;
  return ugv_ros::NumberParam(pnh, "psi_north", 0.0);
}

class BridgeNode final : public ugv_bridge::TelemetrySink {
 public:
  BridgeNode()
      : pnh_("~"),
        start_(ReadStart(pnh_)),
        frame_({start_.x_m, start_.y_m, start_.psi_rad}, ReadNorth(pnh_)),
        odometer_(ugv_ros::Param<std::string>(pnh_, "ekf_config", ""), start_),
        speeds_(MakeSpeedEstimator(pnh_)) {
    const std::string truth_frame = ugv_ros::Param<std::string>(pnh_, "truth_frame", "mission");
    if (truth_frame != "mission" && truth_frame != "firmware")
      throw ugv_bridge::Error(pnh_.getNamespace() + "/truth_frame: '" + truth_frame +
                              "' is not 'mission' or 'firmware'");
    truth_in_mission_frame_ = truth_frame == "mission";
    var_ = ugv_bridge::EkfSensorVariances(ugv_ros::Param<std::string>(pnh_, "ekf_config", ""));
    connect_timeout_s_ = ugv_ros::NumberParam(pnh_, "connect_timeout", 30.0);
    calibration_timeout_s_ = ugv_ros::NumberParam(pnh_, "calibration_timeout", 60.0);
    settle_time_s_ = ugv_ros::NumberParam(pnh_, "settle_time", 1.0);
    wheel_pub_ = nh_.advertise<nav_msgs::Odometry>("wheel_odom", 10);
    imu_pub_ = nh_.advertise<sensor_msgs::Imu>("imu/data", 10);
    joint_pub_ = nh_.advertise<sensor_msgs::JointState>("wheel_speeds", 10);
    mag_pub_ = nh_.advertise<sensor_msgs::MagneticField>("mag", 10);
    truth_pub_ = nh_.advertise<nav_msgs::Odometry>("ground_truth", 50);
    state_pub_ = nh_.advertise<std_msgs::UInt32>("firmware/state", 10, true);
    armed_pub_ = nh_.advertise<std_msgs::Bool>("firmware/armed", 10, true);
    status_pub_ = nh_.advertise<std_msgs::String>("firmware/status", 20);
    const ugv_bridge::FirmwareLinkConfig lc = ReadLinkConfig(pnh_);
    try {
      session_ = std::make_unique<ugv_bridge::FirmwareSession>(lc, this);
    } catch (const ugv_bridge::LinkError& e) {
      throw ugv_bridge::Error(pnh_.getNamespace() + ": " + e.what());
    }
    cmd_sub_ = nh_.subscribe(ugv_ros::Param<std::string>(pnh_, "command_topic", "SMC_cmd"), 10,
                             &BridgeNode::OnCommand, this);
    ROS_INFO(
        "mavlink_bridge_node: udp %s (local) <-> %s (firmware), signing %s, start (%.3f, %.3f, "
        "%.3f)",
        lc.udp_local.c_str(), lc.udp_remote.c_str(),
        lc.signing_key_file.empty() ? "off" : (lc.require_signing ? "required" : "on"), start_.x_m,
        start_.y_m, start_.psi_rad);
  }

  /// The start sequence (the firmware client's); false (with the reason logged)
  /// when a step fails.
  bool Start() {
    ugv_bridge::FwStartOptions o;
    o.connect_timeout_s = connect_timeout_s_;
    o.calibration_timeout_s = calibration_timeout_s_;
    o.settle_time_s = settle_time_s_;
    o.progress = [](const std::string& step) { ROS_INFO("mavlink_bridge_node: %s", step.c_str()); };
    o.on_armed = [this] {
      // Anchor before the first command can move the robot.
      std::lock_guard<std::mutex> lock(mu_);
      frame_.Anchor(
          have_truth_ ? std::optional<ugv_bridge::MissionFrame::Pose2d>(last_truth_) : std::nullopt,
          last_heading_rad_);
      odometer_.Reset(start_);
      speeds_.Reset();
      anchored_ = true;
    };
    const ugv_bridge::FwStartResult r = session_->Start(o);
    if (!r.ok) {
      if (!Stopping())
        ROS_FATAL("mavlink_bridge_node: %s: %s", r.failure.c_str(), r.message.c_str());
      return false;
    }
    driving_ = true;
    ROS_INFO(
        "mavlink_bridge_node: armed, SYS_RUN_AUTO; mission frame anchored (psi_north %.3f rad%s)",
        frame_.psi_north_rad(), have_truth_ ? ", truth re-based" : "");
    return true;
  }

  /// Zero PWM, safe mode, disarm; each waits briefly for its ACK (the firmware
  /// may already be gone when the launch stops everything at once).
  void Stop() {
    {
      // After this no command callback forwards a PWM_cmd: the stop's PWM 0 is the last drive.
      std::lock_guard<std::mutex> lock(cmd_mu_);
      driving_ = false;
    }
    const ugv_bridge::FwStopResult r = session_->Stop(0.3, 2);
    const ugv_bridge::LinkCounters c = session_->counters();
    std::fprintf(
        stderr,
        "mavlink_bridge_node: stop: PWM 0, safe mode %s, disarm %s; frames accepted %llu, "
        "sent %llu, bad "
        "checksum %llu\n",
        ugv_bridge::FwResultName(r.safe).c_str(), ugv_bridge::FwResultName(r.disarm).c_str(),
        static_cast<unsigned long long>(c.accepted), static_cast<unsigned long long>(c.sent),
        static_cast<unsigned long long>(c.bad_checksum));
  }

  /// The node's own shutdown (the session's threads stop before ROS goes away).
  void Close() { session_.reset(); }

 private:
  // ---- ROS -> firmware ----
  void OnCommand(const ugv_ros::PWM_cmd& c) {
    if (!std::isfinite(c.PWM_left) || !std::isfinite(c.PWM_right)) {
      ROS_WARN_THROTTLE(2.0, "mavlink_bridge_node: non-finite PWM command ignored");
      return;
    }
    std::lock_guard<std::mutex> lock(cmd_mu_);
    if (driving_) session_->SendPwm(c.PWM_left, c.PWM_right);
  }

  // ---- firmware -> ROS (receive thread) ----
  ros::Time Stamp(std::uint64_t time_us) {
    const double t_s = 1e-6 * static_cast<double>(time_us);
    const double now_s = ros::Time::now().toSec();
    if (!have_offset_ || std::abs(offset_s_ + t_s - now_s) > 0.5) {
      offset_s_ = now_s - t_s;
      have_offset_ = true;
    }
    return ros::Time(offset_s_ + t_s);
  }

  void OnHeartbeat(const ugv_bridge::FwHeartbeat& h) override {
    std_msgs::UInt32 st;
    st.data = h.custom_mode;
    state_pub_.publish(st);
    std_msgs::Bool armed;
    armed.data = h.armed;
    armed_pub_.publish(armed);
    if (h.custom_mode != last_state_) {
      if (driving_ && h.custom_mode != ugv_bridge::kFwRunAuto)
        ROS_ERROR("mavlink_bridge_node: the firmware left SYS_RUN_AUTO: now %s%s",
                  ugv_bridge::FwStateName(h.custom_mode).c_str(), h.armed ? "" : ", disarmed");
      else
        ROS_INFO("mavlink_bridge_node: firmware state %s%s",
                 ugv_bridge::FwStateName(h.custom_mode).c_str(), h.armed ? ", armed" : "");
      last_state_ = h.custom_mode;
    }
  }

  void OnStatusText(int severity, const std::string& text) override {
    if (severity <= 3)
      ROS_ERROR("firmware: %s", text.c_str());
    else if (severity == 4)
      ROS_WARN("firmware: %s", text.c_str());
    else
      ROS_INFO("firmware: %s", text.c_str());
    std_msgs::String m;
    m.data = text;
    status_pub_.publish(m);
  }

  void OnImu(const ugv_bridge::FwImu& m) override {
    std::lock_guard<std::mutex> lock(mu_);
    last_imu_ = m;
    have_imu_ = true;
  }

  void OnWheelDistance(const ugv_bridge::FwWheelDistance& m) override {
    std::lock_guard<std::mutex> lock(mu_);
    last_wheels_ = m;
    have_wheels_ = true;
  }

  void OnTruth(const ugv_bridge::FwTruth& t) override {
    ugv_bridge::MissionFrame::Pose2d p;
    {
      std::lock_guard<std::mutex> lock(mu_);
      last_truth_ = {t.x_m, t.y_m, t.psi_rad};
      have_truth_ = true;
      if (!anchored_) return;
      p = truth_in_mission_frame_ ? frame_.Truth(last_truth_) : last_truth_;
    }
    nav_msgs::Odometry o;
    o.header.stamp = Stamp(t.time_us);
    o.header.frame_id = "odom";
    o.child_frame_id = "base_link";
    o.pose.pose = ugv_ros::PoseToMsg({p.x_m, p.y_m, p.psi_rad});
    o.twist.twist.linear.x = t.v_m_s;
    o.twist.twist.angular.z = t.omega_rad_s;
    truth_pub_.publish(o);
  }

  /// UGV_MAG_HEADING comes last of one telemetry tick (after HIGHRES_IMU and
  /// WHEEL_DISTANCE of the same sample): the sensor topics are published here.
  void OnMagHeading(const ugv_bridge::FwMagHeading& h) override {
    std::lock_guard<std::mutex> lock(mu_);
    if (h.calibrated) last_heading_rad_ = h.heading_rad;
    if (!anchored_ || !have_wheels_ || !have_imu_) return;
    const std::optional<ugv::client::WheelSpeeds> w =
        speeds_.Update(last_wheels_.time_us, last_wheels_.left_m, last_wheels_.right_m);
    if (!w) return;
    const ugv_bridge::WheelOdometer::Output o =
        odometer_.Update(w->left_rad_s, w->right_rad_s, w->dt_s);
    const ros::Time stamp = Stamp(last_wheels_.time_us);

    sensor_msgs::JointState js;
    js.header.stamp = stamp;
    js.name = {"left_sprocket", "right_sprocket"};
    js.velocity = {w->left_rad_s, w->right_rad_s};
    joint_pub_.publish(js);

    nav_msgs::Odometry wheel;
    wheel.header.stamp = stamp;
    wheel.header.frame_id = "odom";
    wheel.child_frame_id = "base_link";
    wheel.pose.pose = ugv_ros::PoseToMsg(o.pose);
    wheel.twist.twist.linear.x = o.v_m_s;
    wheel.twist.twist.angular.z = o.omega_rad_s;
    for (std::size_t k : {1u, 2u, 3u, 4u}) wheel.twist.covariance[7 * k] = kUnusedVariance;
    wheel.twist.covariance[0] = o.twist_cov[0];
    wheel.twist.covariance[5] = o.twist_cov[1];
    wheel.twist.covariance[30] = o.twist_cov[2];
    wheel.twist.covariance[35] = o.twist_cov[3];
    wheel_pub_.publish(wheel);

    sensor_msgs::Imu imu;
    imu.header.stamp = stamp;
    imu.header.frame_id = "base_link";
    if (h.calibrated) {
      imu.orientation = ugv_ros::YawToQuaternion(frame_.Heading(h.heading_rad));
      imu.orientation_covariance[0] = imu.orientation_covariance[4] = kUnusedVariance;
      imu.orientation_covariance[8] = var_.heading_rad2;
    } else {
      imu.orientation_covariance[0] = -1.0;  // no heading
    }
    imu.angular_velocity.z = last_imu_.gyro_rad_s[2];
    imu.angular_velocity_covariance[0] = imu.angular_velocity_covariance[4] = kUnusedVariance;
    imu.angular_velocity_covariance[8] = var_.gyro_rad2_s2;
    imu.linear_acceleration.x = last_imu_.accel_m_s2[0];
    imu.linear_acceleration.y = last_imu_.accel_m_s2[1];
    imu.linear_acceleration.z = last_imu_.accel_m_s2[2];
    // linear_acceleration_covariance all zero: "covariance unknown" (sensor_msgs/Imu).
    imu_pub_.publish(imu);

    sensor_msgs::MagneticField mag;
    mag.header.stamp = stamp;
    mag.header.frame_id = "base_link";
    mag.magnetic_field.x = 1e-6 * last_imu_.mag_ut[0];  // uT -> T
    mag.magnetic_field.y = 1e-6 * last_imu_.mag_ut[1];
    mag.magnetic_field.z = 1e-6 * last_imu_.mag_ut[2];
    mag_pub_.publish(mag);
  }

  ros::NodeHandle nh_, pnh_;
  ugv_bridge::Pose start_;
  std::mutex mu_;  // telemetry state, frame, odometer (receive thread vs. Start)
  ugv_bridge::MissionFrame frame_;
  ugv_bridge::WheelOdometer odometer_;
  ugv::client::WheelSpeedEstimator speeds_;
  bool anchored_ = false, have_imu_ = false, have_wheels_ = false, have_truth_ = false;
  ugv_bridge::FwImu last_imu_;
  ugv_bridge::FwWheelDistance last_wheels_;
  ugv_bridge::MissionFrame::Pose2d last_truth_;
  double last_heading_rad_ = 0.0;
  bool have_offset_ = false;
  double offset_s_ = 0.0;
  std::uint32_t last_state_ = 0xFFFFFFFFu;
  bool truth_in_mission_frame_ = true;
  // The EKF config's sensor sigmas, squared (ekf_node reads them from the message).
  ugv_bridge::SensorVariances var_;
  double connect_timeout_s_ = 30.0, calibration_timeout_s_ = 60.0, settle_time_s_ = 1.0;
  std::atomic<bool> driving_{false};
  std::mutex cmd_mu_;  // driving_ and the forwarding of a command (callback vs. Stop)
  std::unique_ptr<ugv_bridge::FirmwareSession> session_;
  ros::Publisher wheel_pub_, imu_pub_, joint_pub_, mag_pub_, truth_pub_, state_pub_, armed_pub_,
      status_pub_;
  ros::Subscriber cmd_sub_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "mavlink_bridge_node", ros::init_options::NoSigintHandler);
  ugv_ros::InstallStopSignals();
  int code = 0;
  try {
    BridgeNode node;
    ros::AsyncSpinner spinner(1);
    spinner.start();
    if (node.Start()) {
      while (!Stopping()) ros::WallDuration(0.05).sleep();
    } else if (!Stopping()) {
      code = 1;
    }
    node.Stop();
    spinner.stop();
    node.Close();
  } catch (const ugv_bridge::Error& e) {
    ROS_FATAL("%s: error: %s", ros::this_node::getName().c_str(), e.what());
    code = 1;
  }
  ros::shutdown();
  return code;
}
