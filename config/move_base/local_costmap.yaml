# move_base's ~local_costmap: a 6 x 6 m window rolling with the robot, in frame odom (costmap_2d).
global_frame: odom
robot_base_frame: base_link
update_frequency: 5.0
publish_frequency: 2.0
rolling_window: true
width: 6
height: 6
resolution: 0.05
plugins:
  - {name: obstacles, type: "costmap_2d::ObstacleLayer"}
  - {name: inflation, type: "costmap_2d::InflationLayer"}
# move_base reads these two from here (move_base.cpp): the default clearing_radius.
inscribed_radius: 0.3
circumscribed_radius: 0.3
