# Shared by global_costmap and local_costmap (launch/move_base.launch loads it into both namespaces).
# The simulated AGR: differential drive, round, radius 0.3 m; a planar laser on /scan in frame base_link.
# Names from navigation's costmap_2d: cfg/Costmap2D.cfg, cfg/ObstaclePlugin.cfg, cfg/InflationPlugin.cfg,
# src/costmap_2d_ros.cpp, src/footprint.cpp, plugins/static_layer.cpp, plugins/obstacle_layer.cpp.
robot_base_frame: base_link
robot_radius: 0.3
footprint_padding: 0.0
# Sim time: a starved tf publisher on 2 cores lags by up to a few hundred ms of sim time at the speed-up.
transform_tolerance: 0.5

static_layer:
  map_topic: /map             # the OccupancyGrid the simulator latches
  first_map_only: false
  subscribe_to_updates: false
  track_unknown_space: true   # unknown cells stay unknown (the planners' allow_unknown decides)
  trinary_costmap: true

# Named "obstacles": clear_costmap_recovery's default layer_names is [obstacles].
obstacles:
  observation_sources: scan
  track_unknown_space: false
  footprint_clearing_enabled: true
  combination_method: 1       # maximum
  scan:
    topic: /scan
    sensor_frame: base_link
    data_type: LaserScan
    marking: true
    clearing: true
    inf_is_valid: true        # the sim reports inf where a beam hits nothing: it clears to obstacle_range
    expected_update_rate: 0.0
    observation_persistence: 0.0
    min_obstacle_height: -0.1 # the beams lie at z = 0 in base_link
    max_obstacle_height: 1.0
    obstacle_range: 5.0
    raytrace_range: 6.0

inflation:
  inflation_radius: 0.55
  cost_scaling_factor: 5.0
  inflate_unknown: false
