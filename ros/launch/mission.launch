<!-- A thesis mission (docs/simulation.md) on the ugv_ros nodes:
       plant_node (twin / identified model) -> wheel_odom, imu/data
       ekf_node  -> odometry/filtered
       apf_node  -> APF_output, goal; with the global planner (map:=, planner:=grid) also
                    map (nav_msgs/OccupancyGrid) and plan (nav_msgs/Path)
       smc_node  -> SMC_cmd -> plant_node
     and rosbag recording of the mission's topics; markers_node draws the mission and the
     robot's progress on /markers, and rviz:=true opens RViz with rviz/ugv.rviz.
     simulate:=false replaces plant_node with the firmware and mavlink_bridge_node:
       firmware:=sitl (default) starts build/bin/ugv-firmware on the digital twin
       (scripts/firmware_sitl.sh: fresh storage, so it calibrates the magnetometer first);
       firmware:=external talks to a firmware already running (the robot) at udp_firmware.
     (docs/ros.md). -->
<launch>
  <arg name="mission" default="real"/>            <!-- obstacle-free | obstacles | real | mission YAML -->
  <arg name="map" default=""/>                    <!-- map_server YAML: apf_node plans on it, /map and /plan -->
  <arg name="planner" default=""/>                <!-- grid | none; "": the mission's planner: key, else on with obstacles or a map -->
  <arg name="controller" default="smc"/>          <!-- smc | smc-listing | pid -->
  <arg name="plant" default="twin"/>              <!-- twin | identified model file (JSON) -->
  <arg name="seed" default="1"/>
  <arg name="simulate" default="true"/>
  <arg name="record" default="true"/>
  <arg name="bag" default="$(optenv UGV_BAG_DIR /tmp)/ugv_$(arg mission)_$(arg controller).bag"/>
  <arg name="record_args" default=""/>            <!-- e.g. "duration=60" limits as rosbag record options -->
  <arg name="firmware" default="sitl"/>           <!-- simulate:=false: sitl (start ugv-firmware here) | external -->
  <arg name="firmware_bin" default="$(find ugv_ros)/../build/bin/ugv-firmware"/>
  <arg name="udp_firmware" default="127.0.0.1:14556"/>  <!-- the firmware's udp-local option -->
  <arg name="udp_bridge" default="127.0.0.1:14550"/>    <!-- the bridge's socket = the firmware's udp-remote option -->
  <arg name="signing_key_file" default=""/>       <!-- 64 hex characters; both ends sign with it -->
  <arg name="markers" default="true"/>            <!-- markers_node: goal, obstacles, robot, APF reference, path -->
  <arg name="rviz" default="false"/>              <!-- open RViz (needs markers) -->
  <arg name="rviz_config" default="$(find ugv_ros)/rviz/ugv.rviz"/>

  <node pkg="ugv_ros" type="plant_node" name="plant" if="$(arg simulate)" required="true">
    <param name="mission" value="$(arg mission)"/>
    <param name="plant" value="$(arg plant)"/>
    <param name="seed" value="$(arg seed)"/>
  </node>
  <group unless="$(arg simulate)">
    <node pkg="ugv_ros" type="firmware_sitl.sh" name="firmware" if="$(eval firmware == 'sitl')" required="true"
          args="$(arg firmware_bin) --udp-local $(arg udp_firmware) --udp-remote $(arg udp_bridge) --seed $(arg seed) --signing-key=$(arg signing_key_file)"/>
    <node pkg="ugv_ros" type="mavlink_bridge_node" name="bridge" required="true">
      <param name="mission" value="$(arg mission)"/>
      <param name="udp_local" value="$(arg udp_bridge)"/>
      <param name="udp_remote" value="$(arg udp_firmware)"/>
      <param name="signing_key_file" value="$(arg signing_key_file)"/>
    </node>
  </group>
  <node pkg="ugv_ros" type="ekf_node" name="ekf" required="true">
    <param name="mission" value="$(arg mission)"/>
  </node>
  <node pkg="ugv_ros" type="apf_node" name="apf" required="true">
    <param name="mission" value="$(arg mission)"/>
    <param name="map" value="$(arg map)"/>
    <param name="planner" value="$(arg planner)"/>
  </node>
  <node pkg="ugv_ros" type="smc_node" name="smc" required="true">
    <param name="controller" value="$(arg controller)"/>
  </node>
  <node pkg="ugv_ros" type="markers_node" name="markers" if="$(eval markers or rviz)">
    <param name="mission" value="$(arg mission)"/>
  </node>
  <node pkg="rviz" type="rviz" name="rviz" if="$(arg rviz)" args="-d $(arg rviz_config)" required="false"/>
  <node pkg="rosbag" type="record" name="record" if="$(arg record)"
        args="$(arg record_args) -O $(arg bag) /APF_output /SMC_cmd /odometry/filtered /goal /wheel_odom /imu/data /wheel_speeds /ground_truth /firmware/state /firmware/armed /plan"/>
</launch>
