<!-- A thesis mission (SPEC §8) on the ugv_ros nodes:
       plant_node (twin / identified model) -> wheel_odom, imu/data
       ekf_node  -> odometry/filtered
       apf_node  -> APF_output, goal
       smc_node  -> SMC_cmd -> plant_node
     and rosbag recording of the mission's topics.
     simulate:=false leaves the plant out: run mavlink_bridge_node against the firmware instead
     (docs/ros.md). -->
<launch>
  <arg name="mission" default="real"/>            <!-- obstacle-free | obstacles | real | mission YAML -->
  <arg name="controller" default="smc"/>          <!-- smc | smc-listing | pid -->
  <arg name="plant" default="twin"/>              <!-- twin | identified model file (JSON) -->
  <arg name="seed" default="1"/>
  <arg name="simulate" default="true"/>
  <arg name="record" default="true"/>
  <arg name="bag" default="$(optenv UGV_BAG_DIR /tmp)/ugv_$(arg mission)_$(arg controller).bag"/>
  <arg name="record_args" default=""/>            <!-- e.g. "duration=60" limits as rosbag record options -->

  <node pkg="ugv_ros" type="plant_node" name="plant" if="$(arg simulate)" required="true">
    <param name="mission" value="$(arg mission)"/>
    <param name="plant" value="$(arg plant)"/>
    <param name="seed" value="$(arg seed)"/>
  </node>
  <node pkg="ugv_ros" type="ekf_node" name="ekf" required="true">
    <param name="mission" value="$(arg mission)"/>
  </node>
  <node pkg="ugv_ros" type="apf_node" name="apf" required="true">
    <param name="mission" value="$(arg mission)"/>
  </node>
  <node pkg="ugv_ros" type="smc_node" name="smc" required="true">
    <param name="controller" value="$(arg controller)"/>
  </node>
  <node pkg="rosbag" type="record" name="record" if="$(arg record)"
        args="$(arg record_args) -O $(arg bag) /APF_output /SMC_cmd /odometry/filtered /goal /wheel_odom /imu/data /wheel_speeds /ground_truth"/>
</launch>
