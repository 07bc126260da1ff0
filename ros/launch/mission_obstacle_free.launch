<!-- Thesis mission 'obstacle-free' (SPEC §8). Arguments as launch/mission.launch. -->
<launch>
  <arg name="controller" default="smc"/>
  <arg name="plant" default="twin"/>
  <arg name="simulate" default="true"/>
  <arg name="record" default="true"/>
  <arg name="bag" default="$(optenv UGV_BAG_DIR /tmp)/ugv_obstacle-free_$(arg controller).bag"/>
  <arg name="record_args" default=""/>
  <include file="$(find ugv_ros)/launch/mission.launch">
    <arg name="mission" value="obstacle-free"/>
    <arg name="controller" value="$(arg controller)"/>
    <arg name="plant" value="$(arg plant)"/>
    <arg name="simulate" value="$(arg simulate)"/>
    <arg name="record" value="$(arg record)"/>
    <arg name="bag" value="$(arg bag)"/>
    <arg name="record_args" value="$(arg record_args)"/>
  </include>
</launch>
