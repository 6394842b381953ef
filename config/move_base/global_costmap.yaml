# move_base's ~global_costmap: the static map with the laser's obstacles, in frame map (costmap_2d).
# The static layer sizes this costmap to /map and takes its resolution from it: /map should be 0.1 m.
global_frame: map
robot_base_frame: base_link
update_frequency: 2.0
publish_frequency: 1.0
rolling_window: false
resolution: 0.1
always_send_full_costmap: false
plugins:
  - {name: static_layer, type: "costmap_2d::StaticLayer"}
  - {name: obstacles, type: "costmap_2d::ObstacleLayer"}
  - {name: inflation, type: "costmap_2d::InflationLayer"}
