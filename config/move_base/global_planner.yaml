# GlobalPlanner (navigation's global_planner: cfg/GlobalPlanner.cfg, src/planner_core.cpp). Its plan goes
# to /move_base/GlobalPlanner/plan.
GlobalPlanner:
  allow_unknown: true
  default_tolerance: 0.0
  use_dijkstra: true
  use_quadratic: true
  use_grid_path: false
  old_navfn_behavior: false
  lethal_cost: 253
  neutral_cost: 50
  cost_factor: 3.0
  orientation_mode: 1         # forward
  orientation_window_size: 1
  publish_potential: false
  outline_map: true
  planner_window_x: 0.0
  planner_window_y: 0.0
