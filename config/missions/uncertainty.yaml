# Monte-Carlo uncertainty (docs/simulation.md), the built-in default of `ugv montecarlo`.
# Each run draws every quantity uniformly from its range (docs/simulation.md).
version: 1
motor_gain_fraction: 0.20          # per-side PWM -> motor gain in [1 - 0.2, 1 + 0.2] (both plants)
dead_zone_us: [0, 800]             # us, extra PWM dead band (identified plants)
friction_scale: [0.8, 1.25]        # twin: stiction and Coulomb friction scale (moves its dead zone)
slip_fraction: [0.0, 0.10]         # longitudinal track slip, both tracks (identified plants)
track_width_scale: [1.0, 1.15]     # effective / nominal track width, skid-steer (identified plants)
traction_scale: [0.7, 1.0]         # twin: traction coefficient scale
wheel_speed_noise_rad_s: 0.2       # rad/s, 1-sigma noise on the measured wheel speeds (both plants)
