# Xbox-style pads on Linux's xpad driver (Xbox 360, Xbox One, and the many
# third-party pads in XInput mode): left stick up = forward, right stick
# left/right = turn. evdev reports ABS_Y negative for "up", hence the inversion.
name: xbox
match:
  - {vendor: 0x045e}        # Microsoft
  - {name: "x-box"}
  - {name: "xbox"}
  - {name: "xinput"}
forward: {axis: ABS_Y, invert: true}
turn: {axis: ABS_RX}
buttons:
  arm: BTN_START            # Start / Menu
  disarm: BTN_SELECT        # Back / View
  mode: BTN_MODE            # Guide (Xbox button)
  stop: BTN_EAST            # B
dead_band: 0.08
expo: 0.3
speed_limit: 1.0
turn_limit: 0.7
