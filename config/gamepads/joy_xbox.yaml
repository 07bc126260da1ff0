# sensor_msgs/Joy from the ROS `joy` package (joy_node, Linux joystick API) for an
# Xbox-style pad on xpad: axes and buttons are indices into Joy's arrays. joy
# reports "up" and "left" as +1, hence turn (positive = right) is inverted and
# forward is not.
name: joy-xbox
forward: {axis: 1}          # left stick, up/down
turn: {axis: 3, invert: true}  # right stick, left/right
buttons:
  arm: 7                    # Start
  disarm: 6                 # Back
  mode: 8                   # Guide
  stop: 1                   # B
dead_band: 0.08
expo: 0.3
speed_limit: 1.0
turn_limit: 0.7
