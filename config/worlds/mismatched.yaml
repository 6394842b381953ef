# The robot changed after it was profiled (pecc_evaluate --worlds config/worlds/mismatched.yaml).
# The profile stays config/profiles/xavier_reference.csv (the nominal robot); each world gets its own
# EE runs, budgets and oracle. 'set' gives absolute SimParams values, 'scale' factors of the defaults.
worlds:
  nominal:
    description: the robot the profile was taken on
  heavy_payload:
    description: 14 kg on the deck (22 -> 36 kg)
    set: {mass_kg: 36.0}
  rough_floor:
    description: carpet and tiles instead of the lab floor (rolling resistance +60 %, drag +40 %)
    scale: {rolling_decel_mps2: 1.6, drag_decel_per_s: 1.4}
  hot_cpu:
    description: a 35 C room; leakage +50 %, the static SoC draw +20 %
    scale: {cpu_leakage_w_per_v2: 1.5}
    set: {static_rail_w: [[CPU, 0.0], [GPU, 0.40], [SOC, 1.8], [CV, 0.10], [VDDRQ, 0.60]]}
  sensor_draw:
    description: a second camera and a lidar at a higher scan rate (lidar +30 %, camera +40 %)
    scale: {lidar_w: 1.3, camera_w: 1.4}
  worn_robot:
    description: all four at once, milder (payload +6 kg, floor +30 %, leakage +25 %, sensors +15 %)
    set: {mass_kg: 28.0}
    scale: {rolling_decel_mps2: 1.3, cpu_leakage_w_per_v2: 1.25, lidar_w: 1.15, camera_w: 1.15}
