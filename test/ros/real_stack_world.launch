<launch>
  <!-- The real move_base (launch/move_base.launch, the navigation workspace of ./dev.sh nav) driving
       sim_agr's robot in a route's world, with pecc_node beside it as sim_demo.launch wires them; included
       by the real_*.test rostests. Speed-up 2: move_base plans and controls in sim time, and on 2 cores it
       keeps its controller_frequency at 2 (the tests check it), not at 4. -->
  <arg name="work_dir"/>
  <arg name="route" default="RS"/>
  <arg name="seed" default="9"/>
  <arg name="speedup" default="2.0"/>
  <arg name="blocked_at_m" default="-1.0"/>
  <arg name="base_global_planner" default="navfn/NavfnROS"/>
  <arg name="base_local_planner" default="dwa_local_planner/DWAPlannerROS"/>
  <arg name="pecc" default="true" doc="false: the test starts pecc_node itself"/>
  <arg name="mode" default="ee"/>
  <arg name="move_base_respawn" default="false"/>
  <arg name="profile" default="$(find pecc_ros1)/config/profiles/sim_real_stack.csv"
       doc="the simulated AGR profiled under the real move_base"/>

  <arg name="planner_server" value="$(eval '/move_base/' + base_local_planner.split('/')[-1])"/>
  <arg name="plan_topic" value="$(eval '/move_base/' + base_global_planner.split('/')[-1] + '/plan')"/>
  <param name="/use_sim_time" value="true"/>
  <param name="/sim_agr/cpufreq_root"
         command="$(find pecc_ros1)/nodes/sim_agr --make-cpufreq-tree $(arg work_dir)/sysfs"/>
  <node pkg="pecc_ros1" type="sim_agr" name="sim_agr" required="true">
    <param name="move_base" value="real"/>
    <param name="dwa_namespace" value="$(arg planner_server)"/>
    <param name="route" value="$(arg route)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="speedup" value="$(arg speedup)"/>
    <param name="blocked_at_m" value="$(arg blocked_at_m)"/>
    <param name="sysfs_root" value="$(arg work_dir)/sysfs"/>
    <param name="task_log" value="$(arg work_dir)/sim_tasks.jsonl"/>
  </node>
  <include file="$(find pecc_ros1)/launch/move_base.launch">
    <arg name="base_global_planner" value="$(arg base_global_planner)"/>
    <arg name="base_local_planner" value="$(arg base_local_planner)"/>
    <arg name="respawn" value="$(arg move_base_respawn)"/>
    <!-- Time for real_stack_faults to have the master forget the killed one (its port may be reused). -->
    <arg name="respawn_delay" value="2.0"/>
  </include>
  <include if="$(arg pecc)" file="$(find pecc_ros1)/launch/pecc.launch">
    <arg name="profile" value="$(arg profile)"/>
    <arg name="rails" value="$(find pecc_ros1)/config/sim_rails.yaml"/>
    <arg name="mode" value="$(arg mode)"/>
    <arg name="frequency_backend" value="cpufreq"/>
    <arg name="cpufreq_root" value="$(arg work_dir)/sysfs/devices/system/cpu"/>
    <arg name="speed_server" value="$(arg planner_server)"/>
    <arg name="plan_topic" value="$(arg plan_topic)"/>
    <arg name="ledger_path" value="$(arg work_dir)/pecc_ledger.jsonl"/>
    <arg name="output" value="log"/>
  </include>
</launch>
