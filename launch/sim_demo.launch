<launch>
  <!-- PECC on the simulated AGR, no robot needed: sim_agr (robot + move_base stand-in, /clock) + pecc_node
       (cpufreq backend on the sim's fake cpufreq tree, DWA caps on the sim's DWA server, the sim's rails)
       + latency_monitor + demo_client, which drives the route once per controller (EE first, then PECC
       with budget_factor x the EE run's energy, or the given budget), prints a summary table side by
       side and ends the launch.
         roslaunch pecc_ros1 sim_demo.launch
         roslaunch pecc_ros1 sim_demo.launch route:=QU seed:=4 controllers:="ee pecc0 pecc_cal" speedup:=3
       Files (ledger, the sim's task log, demo_client's summary.json, the fake sysfs tree) go to work_dir.
       move_base:=real: the real move_base (launch/move_base.launch; ./dev.sh nav builds it) drives the
       simulated AGR on the route's world, which sim_agr publishes on /map; before each run the robot is put
       back at the route's start (sim_agr's ~reset).
         roslaunch pecc_ros1 sim_demo.launch move_base:=real base_global_planner:=global_planner/GlobalPlanner -->
  <arg name="route" default="RS" doc="RS | PT | QU | profiling (pecc_ros1.sim.routes)"/>
  <arg name="seed" default="3" doc="the route's unknown obstacles (the same for every controller; 9: two
       blocking ones, the plan grows 22 %)"/>
  <arg name="move_base" default="standin" doc="standin: sim_agr plays move_base too; real: the real move_base drives it"/>
  <arg name="base_global_planner" default="navfn/NavfnROS" doc="with move_base:=real: navfn/NavfnROS | global_planner/GlobalPlanner"/>
  <arg name="base_local_planner" default="dwa_local_planner/DWAPlannerROS"
       doc="with move_base:=real: dwa_local_planner/DWAPlannerROS | base_local_planner/TrajectoryPlannerROS"/>
  <arg name="wall_clock" default="false" doc="true: no /clock, every node on wall time at speed-up 1, as on a robot"/>
  <arg name="speedup" default="$(eval 1.0 if str(wall_clock).lower() == 'true' else (2.0 if move_base == 'real' else 4.0))"
       doc="sim time per wall second (2 under the real move_base: it plans and controls in sim time)"/>
  <arg name="controllers" default="ee pecc0 pecc_cal" doc="pecc_node modes driven in turn (ee first)"/>
  <arg name="budget" default="0.0" doc="energy budget of the PECC runs [J]; 0 = budget_factor x EE's energy"/>
  <arg name="budget_factor" default="1.15"/>
  <arg name="rd_des" default="0.5" doc="RD_des [m]"/>
  <arg name="profile" default="$(eval find('pecc_ros1') + '/config/profiles/' + ('sim_real_stack.csv' if move_base == 'real' else 'xavier_reference.csv'))"
       doc="the profile (move_base:=real: the simulated AGR profiled under the real move_base)"/>
  <arg name="work_dir" default="/tmp/pecc_sim_demo/$(anon demo)" doc="ledger, sim task log, fake sysfs"/>
  <arg name="latency_monitor" default="true" doc="run latency_monitor (observed latency and RD in the table)"/>
  <arg name="demo_client" default="true" doc="false: only the simulated robot and pecc_node (ros_eval drives them)"/>
  <arg name="demo_client_required" default="true" doc="the client's end ends the launch (rosrun pecc_ros1 sim_demo sets false and ends it itself)"/>
  <arg name="pose_source" default="" doc="pecc_node's ~pose_source: tf | feedback | auto ('': its default)"/>
  <arg name="rviz" default="false" doc="true: open RViz on rviz/pecc.rviz (the plan coloured by PECC's predicted energy)"/>
  <arg name="output" default="screen"/>

  <param name="/use_sim_time" value="$(eval str(wall_clock).lower() != 'true')"/>

  <!-- Made while the launch file is read, before any node starts: pecc_node's cpufreq backend needs it at
       start-up. The command prints the tree's cpu root. -->
  <param name="/sim_agr/cpufreq_root"
         command="$(find pecc_ros1)/nodes/sim_agr --make-cpufreq-tree $(arg work_dir)/sysfs"/>

  <arg name="real" value="$(eval move_base == 'real')"/>
  <!-- The local planner's server (the speed cap) and the global planner's plan, by plugin name. -->
  <arg name="planner_server" value="$(eval '/move_base/' + (base_local_planner.split('/')[-1] if real else 'DWAPlannerROS'))"/>
  <arg name="plan_topic" value="$(eval '/move_base/' + (base_global_planner.split('/')[-1] if real else 'NavfnROS') + '/plan')"/>

  <node pkg="pecc_ros1" type="sim_agr" name="sim_agr" output="$(arg output)" required="true">
    <param name="move_base" value="$(arg move_base)"/>
    <param name="dwa_namespace" value="$(arg planner_server)"/>
    <param name="route" value="$(arg route)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="speedup" value="$(arg speedup)"/>
    <param name="wall_clock" value="$(arg wall_clock)"/>
    <param name="sysfs_root" value="$(arg work_dir)/sysfs"/>
    <param name="task_log" value="$(arg work_dir)/sim_tasks.jsonl"/>
  </node>

  <include if="$(arg real)" file="$(find pecc_ros1)/launch/move_base.launch">
    <arg name="base_global_planner" value="$(arg base_global_planner)"/>
    <arg name="base_local_planner" value="$(arg base_local_planner)"/>
  </include>

  <include file="$(find pecc_ros1)/launch/pecc.launch">
    <arg name="profile" value="$(arg profile)"/>
    <arg name="rails" value="$(find pecc_ros1)/config/sim_rails.yaml"/>
    <arg name="mode" value="ee"/>
    <arg name="frequency_backend" value="cpufreq"/>
    <arg name="cpufreq_root" value="$(arg work_dir)/sysfs/devices/system/cpu"/>
    <arg name="speed_server" value="$(arg planner_server)"/>
    <arg name="plan_topic" value="$(arg plan_topic)"/>
    <arg name="pose_source" value="$(arg pose_source)"/>
    <arg name="ledger_path" value="$(arg work_dir)/pecc_ledger.jsonl"/>
    <arg name="output" value="$(arg output)"/>
  </include>

  <include if="$(arg latency_monitor)" file="$(find pecc_ros1)/launch/latency_monitor.launch">
    <arg name="rd_des" value="$(arg rd_des)"/>
    <arg name="output" value="log"/>
  </include>

  <node if="$(arg demo_client)" pkg="pecc_ros1" type="demo_client" name="demo_client" output="screen"
        required="$(arg demo_client_required)">
    <param name="route" value="$(arg route)"/>
    <param name="controllers" value="$(arg controllers)"/>
    <param name="budget" value="$(arg budget)"/>
    <param name="budget_factor" value="$(arg budget_factor)"/>
    <param name="rd_des" value="$(arg rd_des)"/>
    <param name="ledger_path" value="$(arg work_dir)/pecc_ledger.jsonl"/>
    <param name="summary_path" value="$(arg work_dir)/summary.json"/>
    <param if="$(arg real)" name="reset_service" value="/sim_agr/reset"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find pecc_ros1)/rviz/pecc.rviz"
        output="log"/>
</launch>
