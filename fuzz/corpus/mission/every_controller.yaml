version: 1
name: every-controller
start: {x_m: 0, y_m: 0, psi_rad: 0}
goal: {x_m: 6, y_m: 3}
obstacles:
  - {x_m: 2, y_m: 3.5, radius_m: 0}
  - {x_m: 3, y_m: 1, radius_m: 0}
  - {x_m: 4, y_m: 2.5, radius_m: 0}
  - {x_m: 5, y_m: 3, radius_m: 0}
  - {x_m: 1, y_m: -1, radius_m: 0.25}
goal_tolerance_m: 0.1
timeout_s: 120
sample_time_s: 0.1
collision_radius_m: 0.16
apf: {k_att: 1, d_m: 1, eta: 0.2, rho0_m: 0.8, v_max_m_s: 0.45, theta_rad: 1, h: 2, min_distance_m: 0.02}
stuck: {window_s: 6, progress_m: 0.05, escape: true, escape_duration_s: 6, max_escapes: 3}
controllers:
  pid:
    heading_kd: 0.05
    heading_ki: 0.02
    heading_kp: 0.35
    heading_tau_d_s: 0.2
    k_ff: 1
    omega_max: 0.1
    pwm_scale_us: 20000
    sample_time_s: 0.1
    speed_kd: 0
    speed_ki: 1
    speed_kp: 0.8
    speed_tau_d_s: 0.2
    v_max: 0.45
    v_min: 0
  smc:
    eps1: 0.3
    eps2: 0.9
    min_denominator: 0.001
    omega_max: 0.1
    p1: 0.77
    p2: 0.5
    pwm_limit_us: 20000
    pwm_scale_us: 20000
    q1: 0.9
    q2: 0.01
    sample_time_s: 0.1
    v_max: 0.45
    v_min: 0
  smc-listing:
    eps1: 0.3
    eps2: 0.9
    min_denominator: 0.001
    omega_max: 0.1
    p1: 0.7
    p2: 0.5
    pwm_limit_us: 20000
    pwm_scale_us: 20000
    q1: 0.9
    q2: 0.01
    sample_time_s: 0.1
    v_max: 0.45
    v_min: 0
  smc-robust:
    dead_zone_blend_m_s: 0.02
    dead_zone_us: 3200
    duty_max: 0.6
    eps1: 0.05
    eps2: 0.3
    k_y: 10
    lead_max_m: 0.3
    min_denominator: 0.2
    omega_max_rad_s: 1.5
    p1: 0.05
    p2: 0.4
    pwm_period_us: 20000
    q1: 1
    q2: 1
    sample_time_s: 0.1
    speed_per_duty_m_s: 0.64
    track_integral_max: 0.25
    track_ki: 3
    track_kp: 0.5
    track_width_m: 0.18
    turn_enter_rad: 1
    turn_exit_rad: 0.25
    turn_gain: 2
    turn_rate_max_rad_s: 1.2
    v_max_m_s: 0.3
    v_min_m_s: 0
    v_ref_scale: 0.5
