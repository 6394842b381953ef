<launch>
  <!-- The soak's world (bench/soak.py, test/ros/pecc_soak.test): sim_agr at a speed-up + pecc_node wired
       as sim_demo.launch wires it (sim rails, cpufreq backend on the sim's tree, DWA stand-in) +
       latency_monitor with the RD guard closing the loop through pecc_node (~speed_limit_topic) and
       releasing at pecc_node's own cap (~chosen_speed_cap_mps). Files go to work_dir. -->
  <arg name="work_dir"/>
  <arg name="speedup" default="4.0" doc="sim time per wall second (pecc_node keeps up to ~5 on 2 cores)"/>
  <arg name="mode" default="pecc_delta" doc="pecc_node's mode (delta: the defaults' 10 s)"/>
  <arg name="seed" default="3"/>
  <arg name="latency_monitor" default="true"/>
  <arg name="output" default="log"/>

  <param name="/use_sim_time" value="true"/>
  <param name="/sim_agr/cpufreq_root"
         command="$(find pecc_ros1)/nodes/sim_agr --make-cpufreq-tree $(arg work_dir)/sysfs"/>

  <node pkg="pecc_ros1" type="sim_agr" name="sim_agr" required="true" output="$(arg output)">
    <param name="route" value="RS"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="speedup" value="$(arg speedup)"/>
    <param name="sysfs_root" value="$(arg work_dir)/sysfs"/>
    <param name="task_log" value="$(arg work_dir)/sim_tasks.jsonl"/>
  </node>

  <include file="$(find pecc_ros1)/launch/pecc.launch">
    <arg name="rails" value="$(find pecc_ros1)/config/sim_rails.yaml"/>
    <arg name="mode" value="$(arg mode)"/>
    <arg name="frequency_backend" value="cpufreq"/>
    <arg name="cpufreq_root" value="$(arg work_dir)/sysfs/devices/system/cpu"/>
    <arg name="ledger_path" value="$(arg work_dir)/pecc_ledger.jsonl"/>
    <arg name="output" value="$(arg output)"/>
  </include>

  <include if="$(arg latency_monitor)" file="$(find pecc_ros1)/launch/latency_monitor.launch">
    <arg name="guard_enabled" value="true"/>
    <arg name="guard_ceiling_topic" value="/pecc/chosen_speed_cap_mps"/>
    <arg name="output" value="$(arg output)"/>
  </include>
</launch>
