"""The simulated autonomous ground robot (robot + move_base stand-in), ROS-free and deterministic per seed.

Modules: routes (named routes, unknown obstacles per seed), params (SimParams: every constant),
compute (e2e latency and computing-rail power of (f, s_max)), course (the driven path and its speed
limits), planning (the planning cycle and obstacle detection), drive (motor controller, watchdog, the
energy of every rail, sensor noise), physics (AgrSim: the front composing them on one clock), run
(RunSummary, run_fixed_pair), session (SimSession: tasks on one robot, behind the sim_agr node), lidar
(scan ranges), pacing (sim time against wall time).
"""
