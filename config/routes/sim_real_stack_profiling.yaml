# The simulated AGR's profiling route under the real move_base (sim_agr ~move_base real, route profiling):
# from the route's start (0,0) along the 60 m straight with its cluttered corridor, round the corner to
# (60,14). sim_agr's ~reset puts the robot back at the start before each run (profile_sweep
# --reset-service /sim_agr/reset), so there is no start pose to drive to.
name: profiling
frame_id: map
goals:
  - {x: 60.0, y: 14.0, yaw: 1.5708}
