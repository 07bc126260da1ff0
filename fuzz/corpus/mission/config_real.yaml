# Thesis §5.2 (docs/simulation.md): the "real" mission, q0 = (0, 0, 0) to (1, -1), no obstacles.
# Thesis result: completes; simulated about 7 s, on the real robot 9.1 s with a worse path.
# Same as the built-in mission `real` (a test keeps them equal).
version: 1
name: real
start: {x_m: 0, y_m: 0, psi_rad: 0}   # m, m, rad
goal: {x_m: 1, y_m: -1}               # m
obstacles: []                         # list of {x_m, y_m, radius_m (optional, default 0)}
goal_tolerance_m: 0.1                 # m, goal reached within this distance (docs/simulation.md)
timeout_s: 40                         # s, mission abandoned after this
sample_time_s: 0.1                    # s, guidance and control period (10 Hz, as on the robot)
collision_radius_m: 0.16              # m, robot half-diagonal: closer to an obstacle surface is a collision
apf:                                  # the laws and the choice of these values: docs/simulation.md
  k_att: 1                            # K, attractive gain
  d_m: 1                              # m, quadratic-to-conic switch distance
  eta: 0.2                            # repulsive gain
  rho0_m: 0.8                         # m, obstacle influence distance
  v_max_m_s: 0.45                     # m/s, V_max (the SMC's v_c cap: 45 % duty)
  theta_rad: 1                        # rad, heading error at which V_d = V_max / 2
  h: 2                                # speed roll-off exponent
  min_distance_m: 0.02                # m, the repulsive field is clamped below this surface distance
stuck:                                # local-minimum detection (docs/simulation.md)
  window_s: 6                         # s, stuck when the goal distance has not shrunk by
  progress_m: 0.05                    # m, this much within window_s
  escape: false                       # true: vortex escape (repulsion turned +90 deg) instead of ending the mission
  escape_duration_s: 6                # s, length of one escape manoeuvre
  max_escapes: 3                      # escapes before the mission ends as stuck
  # dead_zone_us: 3200                # us, motors' PWM dead band (as commanded) for explaining a stuck end; default: the plant's (docs/simulation.md)
# controllers:                        # optional per-controller settings over the defaults, e.g.
#   pid: {speed_kp: 0.8}
