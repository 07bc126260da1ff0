# Any other pad or joystick (hid-generic): one stick drives both axes, since
# ABS_X and ABS_Y are the only axes every such device has. Buttons follow the
# kernel's gamepad names (docs/firmware.md, "Driving with a gamepad": pass
# --gamepad-map FILE for a device whose buttons differ; evtest shows its codes).
name: generic
forward: {axis: ABS_Y, invert: true}
turn: {axis: ABS_X}
buttons:
  arm: BTN_START
  disarm: BTN_SELECT
  mode: BTN_MODE
  stop: BTN_EAST
dead_band: 0.1
expo: 0.3
speed_limit: 1.0
turn_limit: 0.7
