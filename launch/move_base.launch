<launch>
  <!-- The real move_base (ros-planning/navigation) configured for the simulated AGR: a round differential
       drive (radius 0.3 m, 1.0 m/s, 1.5 m/s^2), /odom, a laser on /scan in frame base_link, the map an
       OccupancyGrid on /map, frames map -> odom -> base_link. The including launch file sets
       /use_sim_time and starts the robot (sim_agr, or a test's publisher).
         roslaunch pecc_ros1 move_base.launch base_global_planner:=global_planner/GlobalPlanner
       Needs the navigation workspace sourced (./dev.sh nav prints its setup.bash). -->
  <arg name="base_global_planner" default="navfn/NavfnROS" doc="navfn/NavfnROS | global_planner/GlobalPlanner"/>
  <arg name="base_local_planner" default="dwa_local_planner/DWAPlannerROS"
       doc="dwa_local_planner/DWAPlannerROS | base_local_planner/TrajectoryPlannerROS"/>
  <arg name="output" default="log"/>
  <arg name="respawn" default="false"/>
  <arg name="respawn_delay" default="0.0" doc="with respawn: seconds between its death and the new one"/>
  <arg name="config_dir" default="$(find pecc_ros1)/config/move_base"/>

  <node pkg="move_base" type="move_base" name="move_base" output="$(arg output)" respawn="$(arg respawn)"
        respawn_delay="$(arg respawn_delay)">
    <param name="base_global_planner" value="$(arg base_global_planner)"/>
    <param name="base_local_planner" value="$(arg base_local_planner)"/>
    <rosparam file="$(arg config_dir)/move_base.yaml" command="load"/>
    <rosparam file="$(arg config_dir)/costmap_common.yaml" command="load" ns="global_costmap"/>
    <rosparam file="$(arg config_dir)/costmap_common.yaml" command="load" ns="local_costmap"/>
    <rosparam file="$(arg config_dir)/global_costmap.yaml" command="load" ns="global_costmap"/>
    <rosparam file="$(arg config_dir)/local_costmap.yaml" command="load" ns="local_costmap"/>
    <!-- Every planner's parameters, whichever runs: rotate_recovery reads TrajectoryPlannerROS's. -->
    <rosparam file="$(arg config_dir)/navfn.yaml" command="load"/>
    <rosparam file="$(arg config_dir)/global_planner.yaml" command="load"/>
    <rosparam file="$(arg config_dir)/dwa_local_planner.yaml" command="load"/>
    <rosparam file="$(arg config_dir)/base_local_planner.yaml" command="load"/>
  </node>
</launch>
