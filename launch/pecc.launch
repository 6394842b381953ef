<launch>
  <!-- PECC beside an unmodified move_base (NavfnROS + DWAPlannerROS).
         roslaunch pecc_ros1 pecc.launch frequency_backend:=cpufreq mode:=pecc_delta
       Parameters come from config (then overrides, then the rails YAML); an argument given here wins.
       The tunables (cfg/PECC.cfg) stay settable at run time, GUI-free:
         rosrun dynamic_reconfigure dynparam set /pecc rd_des 0.5 -->
  <arg name="profile" default="$(find pecc_ros1)/config/profiles/xavier_reference.csv"
       doc="profile CSV: f_hz,s_max,power_w,rd_m"/>
  <!-- Instead of profile: the models train_models saved; pecc_node builds the table at start (numpy). -->
  <arg name="models_dir" default="" doc="instead of profile: the directory train_models saved the models in"/>
  <arg name="table_f_hz" default="" doc="with models_dir: frequencies [Hz], comma-separated; '' = the robot's cpufreq ones"/>
  <arg name="table_s_min_mps" default="" doc="with models_dir: lowest speed cap [m/s] ('' = 0.4)"/>
  <arg name="table_s_max_mps" default="" doc="with models_dir: highest speed cap [m/s] ('' = 2.4)"/>
  <arg name="table_s_step_mps" default="" doc="with models_dir: speed step [m/s] ('' = 0.04)"/>
  <!-- The rails must be those the profile's power was summed over (profile_sweep meters every rail under
       /ina_publisher): the default lists the Xavier's six INA3221 rails and the motors' INA260, as
       ina_publisher publishes them and as config/profiles/xavier_reference.csv (and the sim) counts them.
       config/rails_xavier_ina3221.yaml: the six without the motors, for a profile swept without them. -->
  <arg name="rails" default="$(find pecc_ros1)/config/rails_xavier_ina3221_ina260.yaml"
       doc="YAML with the list rails: [{name, topic, type: Float32|Float64|BatteryState}]"/>
  <arg name="config" default="$(find pecc_ros1)/config/pecc_defaults.yaml"
       doc="YAML with the node's parameters and tunables"/>
  <arg name="overrides" default="$(arg config)" doc="a second YAML loaded after config (site settings)"/>
  <!-- Empty: keep the YAML's value. -->
  <arg name="mode" default="" doc="off | fixed | ee | pecc0 | pecc_delta | pecc_cal"/>
  <arg name="frequency_backend" default="" doc="cpufreq | nvpmodel | none"/>
  <arg name="cpufreq_root" default="" doc="sysfs cpu root, e.g. /sys/devices/system/cpu"/>
  <arg name="nvpmodel_conf" default="" doc="e.g. /etc/nvpmodel.conf"/>
  <arg name="speed_server" default="" doc="the local planner's dynamic_reconfigure server"/>
  <arg name="plan_topic" default="" doc="the global planner's plan (nav_msgs/Path), e.g. /move_base/GlobalPlanner/plan"/>
  <arg name="pose_source" default="" doc="tf | feedback | auto"/>
  <arg name="s_max_ceiling_mps" default="" doc="the robot's safe top speed [m/s] (set it on a robot); 0 = none"/>
  <arg name="ledger_path" default="" doc="task ledger (JSON lines); default $ROS_HOME/pecc_ledger.jsonl"/>
  <!-- true: start ina_publisher (launch/ina_publisher.launch) on the same rails YAML; it refuses to start
       when a rail of the YAML is missing on the robot, so no rail goes unmetered. -->
  <arg name="ina_publisher" default="false" doc="start ina_publisher for the rails (a robot's INA3221/INA260)"/>
  <arg name="ina260_address" default="" doc="with ina_publisher: the INA260's I2C address (e.g. 0x45)"/>
  <arg name="i2c_bus" default="1" doc="with ina_publisher: the INA260's I2C bus"/>
  <arg name="node_name" default="pecc"/>
  <arg name="output" default="screen"/>

  <include if="$(arg ina_publisher)" file="$(find pecc_ros1)/launch/ina_publisher.launch">
    <arg name="rails" value="$(arg rails)"/>
    <arg name="ina260_address" value="$(arg ina260_address)"/>
    <arg name="i2c_bus" value="$(arg i2c_bus)"/>
    <arg name="output" value="$(arg output)"/>
  </include>

  <node pkg="pecc_ros1" type="pecc_node" name="$(arg node_name)" output="$(arg output)" required="true">
    <rosparam command="load" file="$(arg config)"/>
    <rosparam command="load" file="$(arg overrides)"/>
    <rosparam command="load" file="$(arg rails)"/>
    <!-- pecc_node refuses ~profile and ~models_dir together: profile only without models_dir. -->
    <param unless="$(eval models_dir != '')" name="profile" value="$(arg profile)"/>
    <param if="$(eval models_dir != '')" name="models_dir" value="$(arg models_dir)"/>
    <param if="$(eval table_f_hz != '')" name="table_f_hz" type="str" value="$(arg table_f_hz)"/>
    <param if="$(eval table_s_min_mps != '')" name="table_s_min_mps" value="$(arg table_s_min_mps)" type="double"/>
    <param if="$(eval table_s_max_mps != '')" name="table_s_max_mps" value="$(arg table_s_max_mps)" type="double"/>
    <param if="$(eval table_s_step_mps != '')" name="table_s_step_mps" value="$(arg table_s_step_mps)" type="double"/>
    <param if="$(eval mode != '')" name="mode" value="$(arg mode)"/>
    <param if="$(eval frequency_backend != '')" name="frequency_backend" value="$(arg frequency_backend)"/>
    <param if="$(eval cpufreq_root != '')" name="cpufreq_root" value="$(arg cpufreq_root)"/>
    <param if="$(eval nvpmodel_conf != '')" name="nvpmodel_conf" value="$(arg nvpmodel_conf)"/>
    <param if="$(eval speed_server != '')" name="speed_server" value="$(arg speed_server)"/>
    <param if="$(eval plan_topic != '')" name="plan_topic" value="$(arg plan_topic)"/>
    <param if="$(eval pose_source != '')" name="pose_source" value="$(arg pose_source)"/>
    <param if="$(eval s_max_ceiling_mps != '')" name="s_max_ceiling_mps" value="$(arg s_max_ceiling_mps)" type="double"/>
    <param if="$(eval ledger_path != '')" name="ledger_path" value="$(arg ledger_path)"/>
  </node>
</launch>
