# NavfnROS (navigation's navfn: src/navfn_ros.cpp). Its plan goes to /move_base/NavfnROS/plan.
NavfnROS:
  allow_unknown: true
  default_tolerance: 0.0
  visualize_potential: false
  planner_window_x: 0.0       # 0: the whole costmap
  planner_window_y: 0.0
