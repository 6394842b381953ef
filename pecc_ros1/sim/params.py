"""Every constant of the simulated AGR, in SI units, with the reason for its value.

SimParams() holds the calibrated defaults; SimParams(name=value, ...) overrides some of them (an unknown
name raises TypeError at construction, so a typo never silently falls back to a default).

The numbers describe a ~22 kg two-hoverboard-motor robot with a Jetson AGX Xavier, an RPLidar S1 and a
camera, calibrated so that profiling the simulator over the paper's grid reproduces the paper's published
figures (see pecc_ros1.profiling.reference and test/unit/test_sim_calibration.py).
"""
import math
from typing import Dict, Tuple


class SimParams(object):
    """Physical, computing and power constants of the simulated AGR (read-only by convention)."""

    # ---------------------------------------------------------------- locomotion (hoverboard drive)
    mass_kg = 22.0
    acc_lim_mps2 = 1.5            # motor controller speed ramp up (a hoverboard robot, below DWA's 2.5)
    dec_lim_mps2 = 2.0            # commanded slow-down ramp while the drive is armed
    brake_decel_mps2 = 1.5        # watchdog safety brake once the command is older than watchdog_brake_s
    rolling_decel_mps2 = 0.09     # rolling resistance: coast deceleration a0 ...
    drag_decel_per_s = 0.005      # ... plus a1 * v (motor iron losses, tyre flex)
    drive_efficiency = 0.85       # battery -> wheel while driving
    regen_efficiency = 0.70       # wheel -> battery while the armed drive slows the robot (FOC regen)
    motor_energized_w = 9.0       # both hoverboard boards armed (gate drivers, FOC, holding current)
    motor_standby_w = 1.5         # boards powered, drive released
    # Re-arming the drive after a watchdog release (resync, current surge). A slow planning loop re-arms
    # once per cycle, i.e. 1/L times a second: more often at (1.11 GHz, 2.0) than at (1.11 GHz, 2.4),
    # which is why the paper measures less power at 2.4 than at 2.0 there (Observation 1).
    rearm_energy_j = 12.0
    breakaway_energy_j = 8.0      # extra for starting from standstill (static friction, full torque)
    restart_pulse_s = 0.3         # the re-arm energy is drawn as a pulse of this length
    stopped_speed_mps = 0.05      # below this the robot counts as stopped (and not "moving" for RD)

    # ---------------------------------------------------------------- motor controller watchdog
    # The controller releases the drive when the last cmd_vel is older than watchdog_release_s (the
    # robot coasts), and brakes to 0 m/s when it is older than watchdog_brake_s. The release threshold
    # sits between the e2e latency at (1.11 GHz, 1.6 m/s) = 0.77 s and at (1.11 GHz, 2.0 m/s) = 0.96 s
    # (+-9 % jitter): stop-and-go at 1.11 GHz from s_max 2.0 on, as in the paper.
    watchdog_release_s = 0.855
    watchdog_brake_s = 1.30

    # ---------------------------------------------------------------- local planner (DWA-like)
    controller_period_s = 0.05    # move_base controller_frequency 20 Hz: shortest planning cycle
    turn_rate_max_radps = 1.6     # max_vel_theta
    lateral_acc_max_mps2 = 1.5
    turn_length_m = 1.0           # arc length over which a plan corner is turned
    plan_decel_mps2 = 1.2         # deceleration the planner plans with ahead of slow sections
    lookahead_s = 0.3             # the planner scores the state this far ahead of the scan
    min_vel_trans_mps = 0.1       # DWA min_vel_trans: slowest commanded forward speed
    goal_tolerance_m = 0.1        # xy_goal_tolerance
    clearance_zone_m = 1.0        # obstacles nearer than this to the path slow the robot ...
    zone_speed_base_mps = 0.35    # ... to base + gain * clearance
    zone_speed_gain_per_s = 1.2
    detection_range_m = 5.0       # an unknown obstacle's detour is planned this far before it starts
    stuck_timeout_s = 60.0        # no progress for this long: the run fails
    max_duration_s = 3600.0       # the run fails when it lasts longer

    # ---------------------------------------------------------------- computing (Xavier, Carmel CPU)
    # e2e latency L = io_latency_s + planning work / f, planning work (Gcycles) = at_1mps * s_max^exponent:
    # at 1.1136 GHz, 0.36 s at s_max 0.4 and 1.16 s at s_max 2.4 (paper, Observation 2).
    io_latency_s = 0.3            # scan age, costmap update period, transport: not sped up by f
    planning_gcycles_at_1mps = 0.2608
    planning_work_exponent = 1.486
    latency_jitter_rel = 0.03     # per-cycle relative std of the latency (clipped at 3 sigma)
    # Core voltage of the DVFS table, V = v0 + v1 * f[GHz]; dynamic power f V^2 (clock + activity busy),
    # busy = demand / f softly capped at busy_cores_max (pecc_ros1.sim.compute). With the locomotion and
    # re-arm constants above they give +55.87 % total power from 1.11 to 2.27 GHz at s_max 0.4 and
    # +61.67 % from s_max 0.4 to 2.4 at 1.11 GHz (paper, Observation 1), ~28 W on an EE run.
    core_volt_v0 = 0.60
    core_volt_v1_per_ghz = 0.19
    clock_w_per_ghz_v2 = 8.3      # clocking the online cores, whatever they do
    activity_w_per_ghz_v2 = 2.5   # per busy core-equivalent
    planning_demand_base_gcps = 0.0    # navigation demand [Gcycles/s] = base + per_mps * s_max ...
    planning_demand_per_mps = 0.796
    busy_cores_max = 1.0          # ... softly capped: the planning pipeline saturates one core
    busy_saturation_sharpness = 8.0
    cpu_leakage_w_per_v2 = 0.9
    dynamic_share = (('CPU', 0.75), ('SOC', 0.15), ('VDDRQ', 0.10))
    static_rail_w = (('CPU', 0.0), ('GPU', 0.40), ('SOC', 1.5), ('CV', 0.10), ('VDDRQ', 0.60))

    # ---------------------------------------------------------------- sensors (SYS5V)
    lidar_w = 2.8
    camera_w = 3.5

    # ---------------------------------------------------------------- power sensors (measurement noise)
    noise_rel = 0.02              # relative std of a rail reading
    noise_abs_w = 0.02            # absolute std of a rail reading

    _NAMES = ()  # type: Tuple[str, ...]  # filled below

    def __init__(self, **overrides):
        unknown = sorted(set(overrides) - set(self._NAMES))
        if unknown:
            raise TypeError('SimParams: unknown parameter(s) %s; known: %s'
                            % (', '.join(unknown), ', '.join(sorted(self._NAMES))))
        for name, value in overrides.items():
            setattr(self, name, value)
        self._check()

    def _check(self):
        for name in self._NAMES:
            value = getattr(self, name)
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError('SimParams.%s must be finite, got %r' % (name, value))
        if not 0.0 < self.watchdog_release_s <= self.watchdog_brake_s:
            raise ValueError('SimParams: need 0 < watchdog_release_s <= watchdog_brake_s')
        for name in ('mass_kg', 'acc_lim_mps2', 'dec_lim_mps2', 'brake_decel_mps2', 'drive_efficiency',
                     'turn_length_m', 'plan_decel_mps2', 'controller_period_s', 'restart_pulse_s'):
            if getattr(self, name) <= 0.0:
                raise ValueError('SimParams.%s must be > 0, got %r' % (name, getattr(self, name)))

    def as_dict(self):
        # type: () -> Dict[str, object]
        return {name: getattr(self, name) for name in self._NAMES}


SimParams._NAMES = tuple(name for name in vars(SimParams)
                         if not name.startswith('_') and not callable(getattr(SimParams, name)))

DEFAULT_PARAMS = SimParams()
