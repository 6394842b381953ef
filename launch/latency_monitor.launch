<launch>
  <!-- latency_monitor: the navigation stack's e2e latency (scan stamp to the next cmd_vel) and observed
       reaction distance (speed x latency), measured from outside it; optionally the RD guard, which
       publishes a speed cap on speed_cap_topic when the observed RD exceeds rd_des over guard_window cycles.
         roslaunch pecc_ros1 latency_monitor.launch
         roslaunch pecc_ros1 latency_monitor.launch guard_enabled:=true rd_des:=0.5 \
             scan_topic:=/front/scan cmd_vel_topic:=/move_base/cmd_vel speed_cap_topic:=/rd_guard/speed_cap_mps
       Outputs: ~latency_s, ~observed_rd_m, ~stats (Float64MultiArray), /diagnostics and, with the guard,
       the latched cap (std_msgs/Float64 [m/s]; +inf = released) on speed_cap_topic.
       The defaults are the node's (pecc_ros1/ros/robot/latency_monitor.py documents every parameter); any
       other parameter can come from a YAML given as params. Under a simulator or a bag, set /use_sim_time
       (use_sim_time:=true): command times are ROS times, so they must be on the scans' clock. -->
  <arg name="guard_enabled" default="false" doc="run the RD guard (publish a speed cap)"/>
  <arg name="rd_des" default="0.5" doc="RD_des [m] the guard holds the observed RD under"/>
  <arg name="window" default="50" doc="planning cycles in the statistics window"/>
  <arg name="guard_window" default="10" doc="planning cycles the guard looks at"/>
  <arg name="guard_ceiling_mps" default="0.0"
       doc="the controller's own speed cap [m/s]: the guard releases once its safe cap reaches it (0: none)"/>
  <arg name="max_latency_s" default="5.0" doc="a scan unanswered for longer is dropped, not a latency [s]"/>
  <arg name="scan_topic" default="/scan" doc="sensor_msgs/LaserScan whose header.stamp starts a cycle"/>
  <arg name="cmd_vel_topic" default="/cmd_vel" doc="geometry_msgs/Twist whose arrival ends the cycle"/>
  <arg name="odom_topic" default="/odom" doc="nav_msgs/Odometry giving the current speed"/>
  <arg name="guard_ceiling_topic" default=""
       doc="std_msgs/Float64: the controller's own speed cap [m/s], overrides guard_ceiling_mps ('': none)"/>
  <arg name="speed_cap_topic" default="" doc="where the guard's cap goes ('': ~speed_cap_mps)"/>
  <arg name="params" default="" doc="a YAML of further ~parameters (e.g. guard_min_fraction), loaded first"/>
  <arg name="use_sim_time" default="" doc="true under a simulator or a bag ('': leave /use_sim_time as it is)"/>
  <arg name="node_name" default="latency_monitor"/>
  <arg name="output" default="screen"/>

  <param if="$(eval use_sim_time != '')" name="/use_sim_time" value="$(arg use_sim_time)"/>

  <node pkg="pecc_ros1" type="latency_monitor" name="$(arg node_name)" output="$(arg output)">
    <rosparam if="$(eval params != '')" command="load" file="$(arg params)"/>
    <param name="guard_enabled" value="$(arg guard_enabled)"/>
    <param name="rd_des" value="$(arg rd_des)"/>
    <param name="window" value="$(arg window)"/>
    <param name="guard_window" value="$(arg guard_window)"/>
    <param name="guard_ceiling_mps" value="$(arg guard_ceiling_mps)"/>
    <param name="max_latency_s" value="$(arg max_latency_s)"/>
    <param name="scan_topic" value="$(arg scan_topic)"/>
    <param name="cmd_vel_topic" value="$(arg cmd_vel_topic)"/>
    <param name="odom_topic" value="$(arg odom_topic)"/>
    <param name="guard_ceiling_topic" value="$(arg guard_ceiling_topic)"/>
    <remap if="$(eval speed_cap_topic != '')" from="~speed_cap_mps" to="$(arg speed_cap_topic)"/>
  </node>
</launch>
