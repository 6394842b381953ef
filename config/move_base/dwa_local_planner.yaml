# DWAPlannerROS (navigation's dwa_local_planner: cfg/DWAPlanner.cfg, base_local_planner's
# src/local_planner_limits/__init__.py, src/dwa_planner*.cpp). A differential drive: no y motion.
# pecc_node sets the speed cap (0.4 to 2.4 m/s) on this server's max_vel_x and max_vel_trans at run time;
# these are the robot's own limits before it does, and what it restores.
DWAPlannerROS:
  odom_topic: /odom
  max_vel_trans: 1.0
  min_vel_trans: 0.1          # the sim's slowest commanded forward speed
  max_vel_x: 1.0
  min_vel_x: 0.0
  max_vel_y: 0.0
  min_vel_y: 0.0
  max_vel_theta: 1.6          # the sim's turn_rate_max_radps
  min_vel_theta: 0.3
  acc_lim_x: 1.5              # the sim's motor ramp (acc_lim_mps2)
  acc_lim_y: 0.0
  acc_lim_theta: 3.2
  acc_lim_trans: 1.5
  trans_stopped_vel: 0.05     # the sim's stopped_speed_mps
  theta_stopped_vel: 0.1
  # The planner stops once inside this, and sim_agr obeys /cmd_vel one e2e latency (up to 0.52 s) late:
  # at 0.1 m the robot ran 0.5-0.8 m past, and as every new plan (1 Hz) resets the latch below, it turned
  # and drove back, 8 s of a 29 m task (docs/testing.md, what the stand-in does differently).
  xy_goal_tolerance: 0.3
  yaw_goal_tolerance: 3.15    # any heading: the stand-in does not simulate the goal's orientation either
  latch_xy_goal_tolerance: true
  prune_plan: true
  sim_time: 1.7
  sim_granularity: 0.025
  angular_sim_granularity: 0.1
  vx_samples: 6
  vy_samples: 1
  vth_samples: 20
  use_dwa: true
  path_distance_bias: 32.0
  goal_distance_bias: 24.0
  occdist_scale: 0.02
  twirling_scale: 0.0
  forward_point_distance: 0.325
  stop_time_buffer: 0.2
  scaling_speed: 0.25
  max_scaling_factor: 0.2
  oscillation_reset_dist: 0.05
  oscillation_reset_angle: 0.2
  publish_traj_pc: false
  publish_cost_grid_pc: false
