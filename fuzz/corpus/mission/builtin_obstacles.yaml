version: 1
name: obstacles
start: {x_m: 0, y_m: 0, psi_rad: 0}
goal: {x_m: 6, y_m: 3}
obstacles:
  - {x_m: 2, y_m: 3.5, radius_m: 0}
  - {x_m: 3, y_m: 1, radius_m: 0}
  - {x_m: 4, y_m: 2.5, radius_m: 0}
  - {x_m: 5, y_m: 3, radius_m: 0}
goal_tolerance_m: 0.1
timeout_s: 120
sample_time_s: 0.1
collision_radius_m: 0.16
apf: {k_att: 1, d_m: 1, eta: 0.2, rho0_m: 0.8, v_max_m_s: 0.45, theta_rad: 1, h: 2, min_distance_m: 0.02}
stuck: {window_s: 6, progress_m: 0.05, escape: false, escape_duration_s: 6, max_escapes: 3}
