"""The simulated AGR's drive: motor controller, its watchdog, and the energy of every rail.

MotorDrive ramps the speed to the last command (acc_lim_mps2 up, dec_lim_mps2 down). Its watchdog
releases the drive when the last command is older than watchdog_release_s (the robot coasts on rolling
resistance, the boards draw standby power), brakes to 0 m/s once it is older than watchdog_brake_s, and
re-arms on the next command (a re-arm pulse; more when starting from standstill). A slow planning loop
thus drives stop-and-go. MOTORS power: energized drive + (rolling + drag + inertia) x speed / efficiency,
regeneration while the armed drive slows the robot, standby while released, re-arm pulses; integrated
exactly over each constant-acceleration piece of motion.

RailEnergy integrates the computing and sensor rails (constant between pair changes) beside the
drive's MOTORS energy, and keeps the mean power of each rail over a window (one AgrSim.step()), which
SensorNoise turns into readings from a random stream of its own, so reading never changes the physics.
"""
import math
import random
from typing import Dict, List, Optional, Tuple

from pecc_ros1.sim import compute
from pecc_ros1.sim.params import DEFAULT_PARAMS, SimParams

PHASE_DRIVE = 'drive'        # drive armed, following the last command
PHASE_COAST = 'coast'        # watchdog released the drive: rolling out
PHASE_BRAKE = 'brake'        # watchdog brakes to standstill
PHASE_STOPPED = 'stopped'    # standing, drive released (also before the first command)

EVENT_TOLERANCE_S = 1e-9     # an event this close ahead counts as reached
_RAMP_PIECE_MPS = 0.05       # speed ramps are split into pieces this fine for the speed percentile
_SPEED_GAP_MPS = 1e-12       # the speed counts as at its command within this


def time_to_cover_s(distance_m, speed_mps, accel_mps2, tau_max_s):
    # type: (float, float, float, float) -> float
    """Time to cover distance_m from speed_mps at constant accel_mps2 (at most tau_max_s)."""
    if distance_m <= 0.0:
        return 0.0
    if abs(accel_mps2) < 1e-12:
        return min(distance_m / speed_mps, tau_max_s) if speed_mps > 0.0 else tau_max_s
    disc = speed_mps * speed_mps + 2.0 * accel_mps2 * distance_m
    if disc < 0.0:
        return tau_max_s
    return min((-speed_mps + math.sqrt(disc)) / accel_mps2, tau_max_s)


class SpeedSamples(object):
    """The time spent at each speed while moving (above stopped_speed_mps), for time-weighted percentiles."""

    def __init__(self, stopped_speed_mps):
        # type: (float) -> None
        self._stopped_speed_mps = stopped_speed_mps
        self.speeds_mps = []  # type: List[float]
        self.durations_s = []  # type: List[float]

    def add(self, tau_s, start_speed_mps, end_speed_mps):
        # type: (float, float, float) -> None
        """A constant-acceleration piece of tau_s from start_speed_mps to end_speed_mps."""
        moving = self._stopped_speed_mps
        if start_speed_mps <= moving and end_speed_mps <= moving:
            return
        pieces = int(abs(end_speed_mps - start_speed_mps) / _RAMP_PIECE_MPS) + 1
        if pieces == 1:
            self.speeds_mps.append(0.5 * (start_speed_mps + end_speed_mps))
            self.durations_s.append(tau_s)
            return
        piece_s = tau_s / pieces
        piece_mps = (end_speed_mps - start_speed_mps) / pieces
        for piece in range(pieces):
            speed_mps = start_speed_mps + (piece + 0.5) * piece_mps
            if speed_mps > moving:
                self.speeds_mps.append(speed_mps)
                self.durations_s.append(piece_s)


class MotorDrive(object):
    """The motor controller and its watchdog: speed, phase, MOTORS energy and stop-and-go counters."""

    def __init__(self, params=DEFAULT_PARAMS):
        # type: (SimParams) -> None
        self.params = params
        self.speed_mps = 0.0
        self.phase = PHASE_STOPPED
        self._cmd_speed_mps = 0.0
        self._cmd_stamp_s = -math.inf
        self._pulse_end_s = -math.inf
        self._pulse_power_w = 0.0
        self.energy_j = 0.0          # MOTORS rail since the start
        self.released_time_s = 0.0
        self.watchdog_releases = 0
        self.rearms = 0
        self.full_stops = 0
        self.samples = SpeedSamples(params.stopped_speed_mps)

    def command(self, speed_mps, stamp_s):
        # type: (float, float) -> None
        """A cmd_vel arrives at stamp_s: follow speed_mps, re-arming a released drive."""
        self._cmd_speed_mps = speed_mps
        self._cmd_stamp_s = stamp_s
        if self.phase != PHASE_DRIVE:
            self._rearm(stamp_s)

    def _rearm(self, stamp_s):
        params = self.params
        energy_j = params.rearm_energy_j
        if self.speed_mps < params.stopped_speed_mps:
            energy_j += params.breakaway_energy_j
        self.rearms += 1
        self._pulse_power_w = energy_j / params.restart_pulse_s
        self._pulse_end_s = stamp_s + params.restart_pulse_s
        self.phase = PHASE_DRIVE

    def acceleration(self):
        # type: () -> Tuple[float, float]
        """(acceleration [m/s^2], time [s] until it changes by itself) in the current phase."""
        params = self.params
        speed_mps = self.speed_mps
        if self.phase == PHASE_DRIVE:
            gap_mps = self._cmd_speed_mps - speed_mps
            if gap_mps > _SPEED_GAP_MPS:
                return params.acc_lim_mps2, gap_mps / params.acc_lim_mps2
            if gap_mps < -_SPEED_GAP_MPS:
                return -params.dec_lim_mps2, -gap_mps / params.dec_lim_mps2
            return 0.0, math.inf
        if speed_mps <= 0.0:
            return 0.0, math.inf
        decel_mps2 = params.rolling_decel_mps2 + params.drag_decel_per_s * speed_mps
        if self.phase == PHASE_BRAKE:
            decel_mps2 += params.brake_decel_mps2
        return -decel_mps2, speed_mps / decel_mps2

    def next_event_s(self, now_s):
        # type: (float) -> float
        """When the drive changes by itself (a watchdog threshold, the end of a re-arm pulse), else inf."""
        event_s = math.inf
        if self.phase == PHASE_DRIVE:
            event_s = self._cmd_stamp_s + self.params.watchdog_release_s
        elif self.phase == PHASE_COAST:
            event_s = self._cmd_stamp_s + self.params.watchdog_brake_s
        if self._pulse_end_s > now_s:
            event_s = min(event_s, self._pulse_end_s)
        return event_s

    def power_w(self, now_s):
        # type: (float) -> float
        """Instantaneous MOTORS power [W]."""
        params = self.params
        pulse_w = self._pulse_power_w if now_s < self._pulse_end_s else 0.0
        if self.phase != PHASE_DRIVE:
            return params.motor_standby_w + pulse_w
        accel_mps2, _ = self.acceleration()
        speed_mps = self.speed_mps
        mech_w = params.mass_kg * (params.rolling_decel_mps2 + params.drag_decel_per_s * speed_mps
                                   + accel_mps2) * speed_mps
        mech_w = mech_w / params.drive_efficiency if mech_w > 0.0 else mech_w * params.regen_efficiency
        return params.motor_energized_w + mech_w + pulse_w

    def move(self, now_s, tau_s, accel_mps2, ramp_left_s, distance_m):
        # type: (float, float, float, float, float) -> None
        """Drive tau_s from now_s at accel_mps2 (as acceleration() gave it, ramp_left_s with it),
        covering distance_m: the new speed, the MOTORS energy and the statistics of the piece."""
        start_mps = self.speed_mps
        end_mps = start_mps + accel_mps2 * tau_s
        if tau_s >= ramp_left_s - 1e-12:
            end_mps = self._cmd_speed_mps if self.phase == PHASE_DRIVE else 0.0
        end_mps = max(end_mps, 0.0)
        if tau_s > 0.0:
            self._add_energy(now_s, tau_s, start_mps, end_mps, accel_mps2, distance_m)
            self.samples.add(tau_s, start_mps, end_mps)
        self.speed_mps = end_mps

    def _add_energy(self, now_s, tau_s, start_mps, end_mps, accel_mps2, distance_m):
        params = self.params
        if self.phase == PHASE_DRIVE:
            if abs(accel_mps2) > 1e-12:
                speed_sq_integral = (end_mps * end_mps * end_mps - start_mps * start_mps * start_mps) / (
                    3.0 * accel_mps2)
            else:
                speed_sq_integral = start_mps * start_mps * tau_s
            mech_j = params.mass_kg * ((params.rolling_decel_mps2 + accel_mps2) * distance_m
                                       + params.drag_decel_per_s * speed_sq_integral)
            mech_j = mech_j / params.drive_efficiency if mech_j > 0.0 else mech_j * params.regen_efficiency
            self.energy_j += params.motor_energized_w * tau_s + mech_j
        else:
            self.energy_j += params.motor_standby_w * tau_s
            self.released_time_s += tau_s
        if self._pulse_end_s > now_s:
            self.energy_j += self._pulse_power_w * tau_s

    def handle_events(self, now_s):
        # type: (float) -> None
        """What happens by itself at now_s: a pulse ends, the watchdog releases or brakes, the robot stops."""
        params = self.params
        if self._pulse_end_s <= now_s + EVENT_TOLERANCE_S:
            self._pulse_power_w = 0.0
        if self.phase == PHASE_DRIVE and now_s >= self._cmd_stamp_s + params.watchdog_release_s - EVENT_TOLERANCE_S:
            self.phase = PHASE_COAST
            self.watchdog_releases += 1
        if self.phase == PHASE_COAST and now_s >= self._cmd_stamp_s + params.watchdog_brake_s - EVENT_TOLERANCE_S:
            self.phase = PHASE_BRAKE
        if self.phase in (PHASE_COAST, PHASE_BRAKE) and self.speed_mps <= 0.0:
            self.phase = PHASE_STOPPED
            self.full_stops += 1

    def halt(self):
        # type: () -> None
        """The robot stands at the goal, drive released."""
        self.speed_mps = 0.0
        self.phase = PHASE_STOPPED


class RailEnergy(object):
    """Energy of every rail: the computing and sensor rails at the pair, plus the drive's MOTORS."""

    def __init__(self, drive, f_hz, s_max_mps, params=DEFAULT_PARAMS):
        # type: (MotorDrive, float, float, SimParams) -> None
        self._drive = drive
        self._params = params
        self.static_j = 0.0          # every rail but MOTORS, since the start
        self._rail_j = dict((rail, 0.0) for rail in compute.RAILS)
        self._synced_s = 0.0
        self._window_start = (0.0, dict(self._rail_j), 0.0)  # type: Tuple[float, Dict[str, float], float]
        self.window_mean_w = None  # type: Optional[Dict[str, float]]
        self._static_rails_w, self._static_w = compute.static_rails_w(f_hz, s_max_mps, params)

    def set_pair(self, f_hz, s_max_mps, now_s):
        # type: (float, float, float) -> None
        """The computing rails follow a new (f_hz, s_max_mps) from now_s on."""
        self.sync(now_s)
        self._static_rails_w, self._static_w = compute.static_rails_w(f_hz, s_max_mps, self._params)

    def add_static(self, tau_s):
        # type: (float) -> None
        """tau_s more of the rails but MOTORS at their present power."""
        if tau_s > 0.0:
            self.static_j += self._static_w * tau_s

    @property
    def total_j(self):
        # type: () -> float
        return self.static_j + self._drive.energy_j

    def rail_energy_j(self, now_s):
        # type: (float) -> Dict[str, float]
        self.sync(now_s)
        energies = dict(self._rail_j)
        energies[compute.MOTOR_RAIL] = self._drive.energy_j
        return energies

    def rail_power_w(self, now_s):
        # type: (float) -> Dict[str, float]
        rails = dict(self._static_rails_w)
        rails[compute.MOTOR_RAIL] = self._drive.power_w(now_s)
        return rails

    def power_w(self, now_s):
        # type: (float) -> float
        return self._static_w + self._drive.power_w(now_s)

    def sync(self, now_s):
        # type: (float) -> None
        """Bring the per-rail energy of the rails but MOTORS up to now_s (constant between changes)."""
        elapsed_s = now_s - self._synced_s
        if elapsed_s > 0.0:
            for rail, power_w in self._static_rails_w.items():
                self._rail_j[rail] += power_w * elapsed_s
        self._synced_s = now_s

    def begin_window(self, now_s):
        # type: (float) -> None
        self.sync(now_s)
        self._window_start = (now_s, dict(self._rail_j), self._drive.energy_j)

    def clear_window(self):
        # type: () -> None
        """No time passed: the readings are the instantaneous power again."""
        self.window_mean_w = None

    def end_window(self, now_s):
        # type: (float) -> None
        """window_mean_w: each rail's mean power since begin_window (None when no time passed)."""
        self.sync(now_s)
        start_s, start_rails_j, start_motor_j = self._window_start
        elapsed_s = now_s - start_s
        if elapsed_s <= 0.0:
            self.window_mean_w = None
            return
        means = dict((rail, (self._rail_j[rail] - start_rails_j[rail]) / elapsed_s) for rail in self._static_rails_w)
        means[compute.MOTOR_RAIL] = (self._drive.energy_j - start_motor_j) / elapsed_s
        self.window_mean_w = means


class SensorNoise(object):
    """The power sensors' measurement noise: a reading is power + N(0, noise_rel |power| + noise_abs_w),
    from a random stream of its own (seeded by key), so reading never perturbs a simulation."""

    def __init__(self, key, params=DEFAULT_PARAMS):
        # type: (str, SimParams) -> None
        self._rng = random.Random('sensor-noise:%s' % key)
        self._params = params

    def apply(self, rails_w):
        # type: (Dict[str, float]) -> Dict[str, float]
        """Noisy readings of the true rail powers rails_w [W]."""
        gauss = self._rng.gauss
        rel, absolute = self._params.noise_rel, self._params.noise_abs_w
        return dict((rail, power + gauss(0.0, rel * abs(power) + absolute)) for rail, power in rails_w.items())


class RailReadout(object):
    """What an INA publisher reports of rails whose true energy is known: each rail's mean power since
    the previous read, with the sensors' noise (the instantaneous power when no time passed)."""

    def __init__(self, noise, start_s=None, start_energy_j=None):
        # type: (SensorNoise, Optional[float], Optional[Dict[str, float]]) -> None
        """start_s, start_energy_j: the first read averages from there (None: it reads the power then)."""
        self._noise = noise
        self._read_s = start_s
        self._read_j = dict(start_energy_j or {})

    def read(self, now_s, energy_j, power_w):
        # type: (float, Dict[str, float], Dict[str, float]) -> Dict[str, float]
        """now_s: the clock; energy_j: each rail's energy so far [J]; power_w: its power now [W]."""
        if self._read_s is not None and now_s > self._read_s:
            elapsed_s = now_s - self._read_s
            means = dict((rail, (energy_j[rail] - self._read_j[rail]) / elapsed_s) for rail in energy_j)
        else:
            means = dict(power_w)
        self._read_s = now_s
        self._read_j = dict(energy_j)
        return self._noise.apply(means)
