# The profile's motor and compute terms are off by 20-50 % either way
# (pecc_evaluate --worlds config/worlds/profile_off.yaml). 'scale' multiplies the SimParams defaults.
worlds:
  motor_plus_30:
    description: motor boards draw 30 % more (energized, re-arm and breakaway)
    scale: {motor_energized_w: 1.3, rearm_energy_j: 1.3, breakaway_energy_j: 1.3}
  motor_minus_30:
    description: motor boards draw 30 % less
    scale: {motor_energized_w: 0.7, rearm_energy_j: 0.7, breakaway_energy_j: 0.7}
  motor_plus_50:
    description: motor boards draw 50 % more
    scale: {motor_energized_w: 1.5, rearm_energy_j: 1.5, breakaway_energy_j: 1.5}
  compute_plus_25:
    description: CPU clock and activity power +25 %
    scale: {clock_w_per_ghz_v2: 1.25, activity_w_per_ghz_v2: 1.25}
  compute_minus_25:
    description: CPU clock and activity power -25 %
    scale: {clock_w_per_ghz_v2: 0.75, activity_w_per_ghz_v2: 0.75}
  all_plus_20:
    description: every power term +20 % (motors, compute, leakage, sensors)
    scale: {motor_energized_w: 1.2, rearm_energy_j: 1.2, breakaway_energy_j: 1.2, clock_w_per_ghz_v2: 1.2,
            activity_w_per_ghz_v2: 1.2, cpu_leakage_w_per_v2: 1.2, lidar_w: 1.2, camera_w: 1.2}
  all_minus_20:
    description: every power term -20 %
    scale: {motor_energized_w: 0.8, rearm_energy_j: 0.8, breakaway_energy_j: 0.8, clock_w_per_ghz_v2: 0.8,
            activity_w_per_ghz_v2: 0.8, cpu_leakage_w_per_v2: 0.8, lidar_w: 0.8, camera_w: 0.8}
