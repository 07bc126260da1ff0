version: 1
name: real
start: {x_m: 0, y_m: 0, psi_rad: 0}
goal: {x_m: 1, y_m: -1}
obstacles: []
goal_tolerance_m: 0.1
timeout_s: 40
sample_time_s: 0.1
collision_radius_m: 0.16
apf: {k_att: 1, d_m: 1, eta: 0.2, rho0_m: 0.8, v_max_m_s: 0.45, theta_rad: 1, h: 2, min_distance_m: 0.02}
stuck: {window_s: 6, progress_m: 0.05, escape: false, escape_duration_s: 6, max_escapes: 3}
