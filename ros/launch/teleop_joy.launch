<!-- Driving by gamepad on ROS (docs/ros.md, "Gamepad: /joy"): joy_teleop_node takes
     sensor_msgs/Joy on /joy and drives the firmware in SYS_RUN_MANUAL (Start arms,
     left stick forward, right stick turn, Back disarms, Guide auto/manual, B stops).
       roslaunch ugv_ros teleop_joy.launch                 # the twin: starts ugv-firmware
       roslaunch ugv_ros teleop_joy.launch firmware:=false udp_remote:=ROBOT:14556
     joy:=true starts the `joy` package's joy_node on dev (/dev/input/js0) at 20 Hz
     autorepeat (a held stick must keep /joy alive: joy_teleop_node takes 0.5 s of
     silence for a lost pad). The package is not in Debian: without it, run any /joy
     publisher (a joy_node from source, rostopic pub, a bag) beside this launch. -->
<launch>
  <arg name="firmware" default="true"/>
  <arg name="firmware_bin" default="$(find ugv_ros)/../build/bin/ugv-firmware"/>
  <arg name="fw_port" default="14556"/>
  <arg name="udp_local" default="127.0.0.1:14550"/>
  <arg name="udp_remote" default="127.0.0.1:$(arg fw_port)"/>
  <arg name="mapping" default="$(find ugv_ros)/../config/gamepads/joy_xbox.yaml"/>
  <arg name="joy" default="false"/>
  <arg name="dev" default="/dev/input/js0"/>
  <node if="$(arg firmware)" pkg="ugv_ros" type="firmware_sitl.sh" name="firmware" required="true"
        args="$(arg firmware_bin) --udp-local 127.0.0.1:$(arg fw_port) --udp-remote $(arg udp_local)"/>
  <node if="$(arg joy)" pkg="joy" type="joy_node" name="joy_node">
    <param name="dev" value="$(arg dev)"/>
    <param name="autorepeat_rate" value="20"/>
    <param name="deadzone" value="0.0"/>  <!-- the mapping's dead band applies -->
  </node>
  <node pkg="ugv_ros" type="joy_teleop_node" name="joy_teleop" required="true" output="screen">
    <param name="udp_local" value="$(arg udp_local)"/>
    <param name="udp_remote" value="$(arg udp_remote)"/>
    <param name="mapping" value="$(arg mapping)"/>
  </node>
</launch>
