#pragma once
// The firmware's log files (docs/firmware.md, "Storage and logger"), described
// once: the firmware's logger writes them (firmware/logger.h) and the import of
// its logs reads them (firmware_logs.h). Each file starts with its header line.

namespace ugv {

/// sensors_NNNN.csv: the header line, with its newline.
inline constexpr const char kFirmwareSensorLogHeader[] =
    "time_s,enc_left_counts,enc_right_counts,omega_left_rad_s,omega_right_rad_s,"
    "gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,accel_x_m_s2,accel_y_m_s2,accel_z_m_s2,"
    "mag_x_ut,mag_y_ut,mag_z_ut,mag_heading_rad,sensors_ok,"
    "truth_x_m,truth_y_m,truth_psi_rad,truth_v_m_s,truth_omega_rad_s\n";

/// actuation_NNNN.csv: the header line, with its newline. `state` is the state
/// machine's state by name (mavlink/system_mode.h: SYS_SAFE, ...).
inline constexpr const char kFirmwareActuationLogHeader[] =
    "time_s,pwm_left_us,pwm_right_us,state,armed\n";

}  // namespace ugv
