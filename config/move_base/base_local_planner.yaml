# TrajectoryPlannerROS (navigation's base_local_planner: cfg/BaseLocalPlanner.cfg,
# src/trajectory_planner_ros.cpp). Only max_vel_x bounds its forward speed (no max_vel_trans).
# rotate_recovery reads acc_lim_theta, max_vel_theta, min_in_place_vel_theta and yaw_goal_tolerance from
# this namespace whichever local planner runs.
TrajectoryPlannerROS:
  holonomic_robot: false
  max_vel_x: 1.0
  min_vel_x: 0.1
  max_vel_theta: 1.6          # the server's limits ...
  min_vel_theta: -1.6
  max_rotational_vel: 1.6     # ... and the one initialize() reads before the server starts
  min_in_place_vel_theta: 0.4
  escape_vel: -0.1
  acc_lim_x: 1.5              # the sim's motor ramp
  acc_lim_y: 0.0
  acc_lim_theta: 3.2
  xy_goal_tolerance: 0.3       # as DWAPlannerROS's (dwa_local_planner.yaml says why)
  yaw_goal_tolerance: 0.3
  latch_xy_goal_tolerance: true
  prune_plan: true
  sim_time: 1.7
  sim_granularity: 0.025
  angular_sim_granularity: 0.1
  vx_samples: 6
  vtheta_samples: 20
  dwa: true
  meter_scoring: true         # the biases are per metre, as DWAPlannerROS's
  path_distance_bias: 32.0
  goal_distance_bias: 24.0
  occdist_scale: 0.02
  heading_lookahead: 0.325
  heading_scoring: false
  oscillation_reset_dist: 0.05
  escape_reset_dist: 0.1
  escape_reset_theta: 0.785
