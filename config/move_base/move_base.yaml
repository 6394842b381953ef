# move_base's own parameters (navigation's move_base: cfg/MoveBase.cfg, src/move_base.cpp;
# clear_costmap_recovery and rotate_recovery: src/*.cpp). base_global_planner and base_local_planner come
# from launch/move_base.launch's arguments.
controller_frequency: 10.0    # DWA's sim period is 1 / controller_frequency
planner_frequency: 1.0        # replan once a second while a goal runs
planner_patience: 5.0         # s without a valid plan before the recovery behaviours (then abort)
controller_patience: 5.0      # s without a valid velocity command before the recovery behaviours
max_planning_retries: -1      # off: the patience decides
oscillation_timeout: 10.0
oscillation_distance: 0.2
shutdown_costmaps: false
make_plan_clear_costmap: true
make_plan_add_unreachable_goal: true
clearing_rotation_allowed: true
recovery_behavior_enabled: true
conservative_reset_dist: 3.0

# move_base's default behaviours made explicit (loadDefaultRecoveryBehaviors without the second rotate).
recovery_behaviors:
  - {name: conservative_reset, type: clear_costmap_recovery/ClearCostmapRecovery}
  - {name: rotate_recovery, type: rotate_recovery/RotateRecovery}
  - {name: aggressive_reset, type: clear_costmap_recovery/ClearCostmapRecovery}
conservative_reset:
  reset_distance: 3.0         # obstacles farther than this from the robot are cleared
  layer_names: [obstacles]
  affected_maps: both
aggressive_reset:
  reset_distance: 1.2         # 4 x the robot's radius, as move_base's default
  layer_names: [obstacles]
  affected_maps: both
rotate_recovery:
  sim_granularity: 0.017
  frequency: 20.0
