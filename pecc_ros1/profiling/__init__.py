"""Profiling: drive the robot (or the simulated AGR) over (f, s_max) pairs into a sweep log.

grid (which pairs, in what order), sweep (the resumable loop and the backend interface), sim_backend
(the simulated AGR in process), goals and recorder (the ROS-free parts of a robot's runs; the ROS
backend is pecc_ros1.ros.tools.sweep_backend), cli (profile_sweep, make_reference_profile) and
reference (the simulator profiled in process). The log format itself is pecc_ros1.sweep_log.
"""
