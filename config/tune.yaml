# ugv tune: the tuned parameters, their bounds and the cost weights (docs/tuning.md).
#
# Each entry is  NAME: {lo: LO, hi: HI}  with optional  log: true  (searched on a
# log scale; needs lo > 0). Only the section of the controller being tuned is used,
# but every section is checked: an unknown controller or setting, lo > hi, or a
# bound the controller refuses is an error, and so is a start value (the
# controller's default, or the value in `ugv tune --settings FILE`) outside [lo, hi].
# A parameter not listed keeps its start value. Add a section for any registered
# controller (`ugv tune --help` lists them) with any of its settings.
version: 1

# Per-run cost, averaged over missions and runs (src/ugv/sim/tuning.h):
#   failure [not success] + time_s_per_m * t / L + cross_track_m * max|e_ct|
#   + clearance_m * max(0, safe_clearance_m - min clearance)
#   + effort * (mean squared duty) + chattering * (mean |dv_c| + |domega_c| per step)
cost:
  failure: 10.0
  time_s_per_m: 0.1
  cross_track_m: 0.5
  clearance_m: 2.0
  safe_clearance_m: 0.35
  effort: 0.1
  chattering: 2.0

controllers:
  smc:            # thesis Table 4.1 / eq. 4.4 (src/ugv/control/smc.h)
    q1: {lo: 0.05, hi: 5.0, log: true}
    p1: {lo: 0.05, hi: 5.0, log: true}
    eps1: {lo: 0.02, hi: 0.98}
    q2: {lo: 0.001, hi: 1.0, log: true}
    p2: {lo: 0.05, hi: 5.0, log: true}
    eps2: {lo: 0.02, hi: 0.98}
  smc-listing:    # the Appendix A listing
    q1: {lo: 0.05, hi: 5.0, log: true}
    p1: {lo: 0.05, hi: 5.0, log: true}
    eps1: {lo: 0.02, hi: 0.98}
    q2: {lo: 0.001, hi: 1.0, log: true}
    p2: {lo: 0.05, hi: 5.0, log: true}
    eps2: {lo: 0.02, hi: 0.98}
  smc-robust:     # src/ugv/control/smc_robust.h: the sliding mode, the virtual vehicle, the
                  # turn in place and the track-speed loop (the actuator model and the dead
                  # zone stay as configured or identified: they describe the robot, not a gain)
    q1: {lo: 0.1, hi: 5.0, log: true}
    p1: {lo: 0.005, hi: 0.5, log: true}
    eps1: {lo: 0.01, hi: 0.5, log: true}
    q2: {lo: 0.1, hi: 5.0, log: true}
    p2: {lo: 0.05, hi: 2.0, log: true}
    eps2: {lo: 0.05, hi: 1.0, log: true}
    k_y: {lo: 1.0, hi: 40.0, log: true}
    v_ref_scale: {lo: 0.2, hi: 1.0}
    v_max_m_s: {lo: 0.15, hi: 0.5}
    omega_max_rad_s: {lo: 0.5, hi: 3.0}
    lead_max_m: {lo: 0.1, hi: 1.0}
    turn_gain: {lo: 0.5, hi: 5.0, log: true}
    turn_rate_max_rad_s: {lo: 0.4, hi: 2.5}
    track_kp: {lo: 0.05, hi: 2.0, log: true}
    track_ki: {lo: 0.3, hi: 10.0, log: true}
  pid:            # src/ugv/control/pid.h
    k_ff: {lo: 0.5, hi: 1.5}
    speed_kp: {lo: 0.05, hi: 5.0, log: true}
    speed_ki: {lo: 0.01, hi: 5.0, log: true}
    speed_kd: {lo: 0.0, hi: 0.5}
    heading_kp: {lo: 0.05, hi: 5.0, log: true}
    heading_ki: {lo: 0.001, hi: 1.0, log: true}
    heading_kd: {lo: 0.0, hi: 0.5}

apf:              # src/ugv/guidance/apf.h
  k_att: {lo: 0.2, hi: 5.0, log: true}
  d_m: {lo: 0.2, hi: 3.0}
  eta: {lo: 0.01, hi: 2.0, log: true}
  rho0_m: {lo: 0.3, hi: 2.0}
  v_max_m_s: {lo: 0.15, hi: 0.6}
  theta_rad: {lo: 0.2, hi: 2.0}
  h: {lo: 1.0, hi: 6.0}
