# pecc_node defaults (loaded by launch/pecc.launch into the node's private namespace, ~).
# Units are SI; docs/ros_api.md ("pecc_node") documents every parameter.

# --- run-time tunables (cfg/PECC.cfg): also settable live, e.g.
#     rosrun dynamic_reconfigure dynparam set /pecc rd_des 0.5
mode: pecc0               # off | fixed | ee | pecc0 | pecc_delta | pecc_cal
rd_des: 0.5               # desired maximum reaction distance RD_des [m]
omega: 1.0                # penalty weight on the reserve epsilon (paper Eq. 1)
delta: 10.0               # decision period of pecc_delta / pecc_cal [s]
budget: 3000.0            # E_b of a task that got none on ~budget or ~set_budget [J]
fixed_f_hz: 0.0           # mode fixed: CPU frequency [Hz]; 0 = the profile's highest
fixed_s_max_mps: 0.0      # mode fixed: speed cap [m/s]; 0 = the profile's highest
stale_after_s: 1.0        # a rail silent this long is stale [s]
cal_hysteresis: 0.02      # pecc_cal: keep the pair unless the new one gains more than this
restore_at_task_end: false  # put DWA and the CPU back as found when each task ends

# --- inputs
plan_topic: /move_base/NavfnROS/plan   # nav_msgs/Path, global frame (GlobalPlanner: /move_base/GlobalPlanner/plan)
move_base_ns: /move_base               # <ns>/status, /result, /goal, /feedback
global_frame: map
base_frame: base_link
pose_source: auto                      # tf | feedback | auto (tf when it works, else feedback base_position)
pose_timeout_s: 3.0                    # s: an older pose counts as none (d_r unknown, the pair is held)
max_power_w: 2000.0                    # samples above this are absurd: dropped and counted [W]
max_budget_j: 1.0e8                    # a larger budget on ~budget / ~set_budget is refused [J]
speed_limit_topic: /latency_monitor/speed_cap_mps  # the RD guard's limit (std_msgs/Float64, +inf = released); '' = none

# --- actuators
s_max_ceiling_mps: 0.0                 # ON A ROBOT, SET THIS to its safe top speed [m/s]: the profile's speeds
                                       # above it are left out; 0 = the profile's own range
speed_server: /move_base/DWAPlannerROS # dynamic_reconfigure server of the local planner
speed_timeout_s: 2.0                   # bound on each wait for the DWA server [s]
speed_retry_max_s: 10.0                # back-off ceiling while it is unreachable [s]
frequency_backend: none                # cpufreq | nvpmodel | none (decide and publish only)
cpufreq_root: /sys/devices/system/cpu
cpufreq_method: userspace              # userspace (governor + scaling_setspeed) | minmax (min = max = f)
nvpmodel_conf: /etc/nvpmodel.conf
nvpmodel_command: nvpmodel             # or a list, e.g. [sudo, -n, nvpmodel]
nvpmodel_modes: {}                     # {f_hz: mode id}; empty = derived from the conf's CPU caps
shutdown_timeout_s: 5.0                # bound on restoring each actuator at shutdown [s]

# --- outputs
control_rate_hz: 5.0                   # control loop: metering, d_r, decisions [Hz]
status_rate_hz: 2.0                    # ~status and /diagnostics [Hz]
# ledger_path: defaults to $ROS_HOME/pecc_ledger.jsonl; '' disables the ledger
# state_path: defaults to $ROS_HOME/pecc_state_<master host>_<port>.json; '' disables it
power_ratio_max_age_s: 86400.0         # a restart starts from the power ratio kept in ~state_path if younger [s]
solver: exact                          # exact (vectorised) | milp (PuLP + CBC, the paper's formulation)
