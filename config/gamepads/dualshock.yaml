# Sony DualShock 4 (hid-sony, hid-playstation) and DualSense (hid-playstation):
# the same evdev layout as the Xbox pads since Linux 4.10 (right stick on
# ABS_RX/ABS_RY, triggers on ABS_Z/ABS_RZ).
name: dualshock
match:
  - {vendor: 0x054c}        # Sony
  - {name: "wireless controller"}
  - {name: "dualsense"}
forward: {axis: ABS_Y, invert: true}
turn: {axis: ABS_RX}
buttons:
  arm: BTN_START            # Options
  disarm: BTN_SELECT        # Share / Create
  mode: BTN_MODE            # PS
  stop: BTN_EAST            # Circle
dead_band: 0.08
expo: 0.3
speed_limit: 1.0
turn_limit: 0.7
