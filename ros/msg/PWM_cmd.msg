# Motor command (thesis §3.2.3): signed pulse widths, -20000 ... 20000 us (sign = direction).
Header header
float64 PWM_left   # [us]
float64 PWM_right  # [us]
