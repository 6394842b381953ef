# Status of the PECC controller for the current navigation task (published latched on ~status).
Header header
string task_id            # move_base goal id, empty between tasks
string mode               # off, fixed, ee, pecc0, pecc_delta, pecc_cal
bool task_active
float64 budget_j          # E_b
float64 energy_consumed_j # E_consumed since the task started
float64 energy_available_j  # E_avail = E_b - E_consumed
float64 remaining_distance_m  # d_r along the current global plan
float64 budget_j_per_m    # E_bpm = E_avail / d_r
float64 f_hz              # chosen CPU frequency (under nvpmodel: the chosen mode's cap, a limit)
string nvpmodel_mode      # the nvpmodel mode the robot runs (name); empty under cpufreq or without a backend
int32 nvpmodel_mode_id    # its id; -1 under cpufreq or without a backend
int32 cpu_cores_online    # CPUs online (cpuN/online); -1 when unknown
float64 cpu_cur_freq_hz   # measured scaling_cur_freq of the first active policy [Hz]; NaN when unknown
float64 s_max_mps         # chosen speed cap
float64 s_max_confirmed_mps  # the speed cap DWA last confirmed holding, min(max_vel_x, max_vel_trans); NaN before DWA was reached
float64 predicted_j_per_m # P^e / s_max of the chosen pair x the task's measured/predicted ratio so far (every mode)
float64 predicted_energy_at_arrival_j  # E_consumed + predicted J/m x d_r
float64 forecast_ebu      # predicted_energy_at_arrival_j / budget_j
float64 epsilon_j_per_m   # reserve the decision needed beyond E_bpm
float64 power_w           # total measured power, sum of the rails' latest values
bool rd_infeasible        # no pair meets rd_des: the smallest-RD pair is used
bool budget_insufficient  # the forecast says the budget will not hold: forecast_ebu > 1
bool reserve_needed       # the last decision needed epsilon > 0 J/m beyond its planning E_bpm (pecc_cal's holds a detour reserve): not a forecast
bool sensor_stale         # at least one rail is stale; its power is estimated from the profile
bool actuator_error       # a speed or frequency write failed
bool ledger_error         # a task record is not on disk: a write failed or hangs (/diagnostics 'Ledger')
bool rd_guard_active      # the RD guard's speed limit is in force: the DWA cap is min(s_max_mps, speed_limit_mps)
float64 speed_limit_mps   # the RD guard's latest speed limit [m/s]; +inf when released (or none received)
bool battery_insufficient   # the task needs more than the battery has left above its reserve (~battery_topic)
float64 battery_available_j # what the battery has left above its reserve [J]; NaN without a usable reading
