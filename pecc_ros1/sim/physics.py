"""AgrSim: the simulated autonomous ground robot (robot + move_base), ROS-free and deterministic per seed.

AgrSim is the front that composes the parts on one (route, seed) and one clock:
- the course: the route with the seed's unknown obstacles' detours (pecc_ros1.sim.course);
- the planning loop and obstacle detection (pecc_ros1.sim.planning.Planner);
- the motor controller with its watchdog (pecc_ros1.sim.drive.MotorDrive), and the energy of every rail
  (computing and SYS5V from the pair by pecc_ros1.sim.compute, MOTORS from the motion: RailEnergy).
It owns the clock, the distance along the course, the pair (f, s_max) and the end of the run (goal,
stuck, timeout), and advances event by event: a cmd_vel publication, a watchdog threshold, the end of a
speed ramp or a re-arm pulse, the goal, a failure. The motion is piecewise constant-acceleration and
integrated exactly between events in plain Python floats (a 100 s run costs a few milliseconds), so
true_energy_j is the integral of true_power_w. measured_rail_power_w() adds seeded sensor noise from its
own random stream: reading it never changes the physics.
"""
import math
from typing import Callable, Dict, List, Optional, Union

import numpy as np

from pecc_ros1.sim.course import get_course
from pecc_ros1.sim.drive import (EVENT_TOLERANCE_S, PHASE_BRAKE, PHASE_COAST, PHASE_DRIVE, PHASE_STOPPED, MotorDrive,
                                 RailEnergy, SensorNoise, time_to_cover_s)
from pecc_ros1.sim.params import DEFAULT_PARAMS, SimParams
from pecc_ros1.sim.planning import PlanningCycle, Planner
from pecc_ros1.sim.routes import Route, get_route

__all__ = ['AgrSim', 'DEFAULT_F_HZ', 'DEFAULT_S_MAX_MPS', 'FAILURE_STUCK', 'FAILURE_TIMEOUT', 'PHASE_BRAKE',
           'PHASE_COAST', 'PHASE_DRIVE', 'PHASE_STOPPED', 'PlanningCycle']

FAILURE_STUCK = 'stuck'
FAILURE_TIMEOUT = 'timeout'

DEFAULT_F_HZ = 2265.6e6      # MAXN
DEFAULT_S_MAX_MPS = 0.55     # DWA's default max_vel_x

_PROGRESS_M = 0.05           # moving less than this does not count as progress (stuck detection)
_YAW_RATE_DS_M = 0.01        # arc step of the yaw-rate finite difference


def _check_positive(name, value):
    # type: (str, float) -> float
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError('%s must be a finite number > 0, got %r' % (name, value))
    return value


class AgrSim(object):
    """The simulated AGR on one (route, seed). Advance it with step(dt_s); read its state in between.

    Its parts are public for a closer look: planner (Planner), drive (MotorDrive), rails (RailEnergy).
    """

    def __init__(self, route, seed, params=None, f_hz=DEFAULT_F_HZ, s_max_mps=DEFAULT_S_MAX_MPS,
                 obstacle_count=None, record_cycles=True):
        # type: (Union[str, Route], int, Optional[SimParams], float, float, Optional[int], bool) -> None
        """route: a Route or its name; seed: any int (obstacles, latency jitter, sensor noise);
        obstacle_count: override how many unknown obstacles the seed places (None: the seed decides);
        record_cycles: keep every PlanningCycle in self.cycles (listeners are called either way)."""
        self.route = get_route(route)
        self.seed = int(seed)
        self.params = DEFAULT_PARAMS if params is None else params
        self.course = get_course(self.route, self.seed, self.params, obstacle_count)
        self._f_hz = _check_positive('f_hz', f_hz)
        self._s_max_mps = _check_positive('s_max_mps', s_max_mps)
        self._noise = SensorNoise('%s:%d' % (self.route.name, self.seed), self.params)
        self.planner = Planner(self.course, self.params, record_cycles)
        self.drive = MotorDrive(self.params)
        self.rails = RailEnergy(self.drive, self._f_hz, self._s_max_mps, self.params)
        self._time_s = 0.0
        self._travelled_m = 0.0
        self._goal_arc_m = max(self.course.length_m - self.params.goal_tolerance_m, 0.0)
        self._done = False
        self._failure_reason = None  # type: Optional[str]
        self._progress_m = 0.0         # travelled_m when progress was last made ...
        self._progress_stamp_s = 0.0   # ... and when
        self._start_cycle()

    # ================================================================== controls
    def set_speed_cap(self, s_max_mps):
        # type: (float) -> None
        """The DWA speed cap (max_vel_x = max_vel_trans) [m/s]; read by the next planning cycle."""
        self._s_max_mps = _check_positive('s_max_mps', s_max_mps)
        self.rails.set_pair(self._f_hz, self._s_max_mps, self._time_s)

    def set_cpu_frequency(self, f_hz):
        # type: (float) -> None
        """The CPU frequency [Hz] (any value; the Xavier's are 1113.6e6 ... 2265.6e6 in the paper).

        The rest of the planning cycle in progress runs at the new frequency.
        """
        f_hz = _check_positive('f_hz', f_hz)
        if not self._done:
            self.planner.rescale(self._time_s, self._f_hz, f_hz)
        self._f_hz = f_hz
        self.rails.set_pair(self._f_hz, self._s_max_mps, self._time_s)

    def add_cycle_listener(self, callback):
        # type: (Callable[[PlanningCycle], None]) -> None
        """callback(cycle) is called at each cmd_vel publication, inside step()."""
        self.planner.add_listener(callback)

    def step(self, dt_s):
        # type: (float) -> None
        """Advance the simulation by dt_s [s] (any length). After the run is over (done), time stays."""
        dt_s = float(dt_s)
        if not (dt_s >= 0.0 and math.isfinite(dt_s)):
            raise ValueError('step: dt_s must be finite and >= 0, got %r' % dt_s)
        if self._done or dt_s == 0.0:
            self.rails.clear_window()  # nothing happened: the readings are the instantaneous power
            return
        self.rails.begin_window(self._time_s)
        end_s = self._time_s + dt_s
        while not self._done and self._time_s < end_s - EVENT_TOLERANCE_S:
            self._advance(end_s)
        self.rails.end_window(self._time_s)

    def run(self):
        # type: () -> None
        """Advance until the run is over (goal reached or failed)."""
        while not self._done:
            self.step(self.params.max_duration_s + 1.0)

    # ================================================================== state: motion
    @property
    def time_s(self):
        # type: () -> float
        return self._time_s

    @property
    def f_hz(self):
        # type: () -> float
        return self._f_hz

    @property
    def s_max_mps(self):
        # type: () -> float
        return self._s_max_mps

    @property
    def speed_mps(self):
        # type: () -> float
        return self.drive.speed_mps

    @property
    def phase(self):
        # type: () -> str
        """Motor controller state: PHASE_DRIVE, PHASE_COAST, PHASE_BRAKE or PHASE_STOPPED."""
        return self.drive.phase

    @property
    def travelled_m(self):
        # type: () -> float
        return self._travelled_m

    @property
    def x_m(self):
        # type: () -> float
        return self.course.pose_at(self._travelled_m, self.params.turn_length_m)[0]

    @property
    def y_m(self):
        # type: () -> float
        return self.course.pose_at(self._travelled_m, self.params.turn_length_m)[1]

    @property
    def yaw_rad(self):
        # type: () -> float
        return self.course.pose_at(self._travelled_m, self.params.turn_length_m)[2]

    @property
    def yaw_rate_radps(self):
        # type: () -> float
        """Current yaw rate [rad/s]: the course's heading change per metre here times the speed."""
        speed_mps = self.drive.speed_mps
        if speed_mps <= 0.0:
            return 0.0
        step_m = _YAW_RATE_DS_M
        arc_m = min(self._travelled_m, max(self.course.length_m - step_m, 0.0))
        yaw_a_rad = self.course.pose_at(arc_m, self.params.turn_length_m)[2]
        yaw_b_rad = self.course.pose_at(arc_m + step_m, self.params.turn_length_m)[2]
        turn_rad = (yaw_b_rad - yaw_a_rad + math.pi) % (2.0 * math.pi) - math.pi
        return turn_rad / step_m * speed_mps

    def speed_samples(self):
        # type: () -> tuple
        """(speeds, durations): the time the robot spent at each speed while moving (for percentiles)."""
        samples = self.drive.samples
        return list(samples.speeds_mps), list(samples.durations_s)

    @property
    def watchdog_releases(self):
        # type: () -> int
        return self.drive.watchdog_releases

    @property
    def rearms(self):
        # type: () -> int
        return self.drive.rearms

    @property
    def full_stops(self):
        # type: () -> int
        return self.drive.full_stops

    @property
    def released_time_s(self):
        # type: () -> float
        """Time the watchdog held the drive released [s]."""
        return self.drive.released_time_s

    # ================================================================== state: the run
    @property
    def done(self):
        # type: () -> bool
        """The run is over: goal reached (succeeded) or failed (failure_reason)."""
        return self._done

    @property
    def succeeded(self):
        # type: () -> bool
        return self._done and self._failure_reason is None

    @property
    def failure_reason(self):
        # type: () -> Optional[str]
        """None, FAILURE_STUCK (no progress for stuck_timeout_s) or FAILURE_TIMEOUT (max_duration_s)."""
        return self._failure_reason

    # ================================================================== state: planning
    @property
    def plan_version(self):
        # type: () -> int
        """1 for the initial plan, +1 at every replan (an unknown obstacle detected)."""
        return self.planner.plan_version

    @property
    def plan_xy_m(self):
        # type: () -> np.ndarray
        """The current global plan, N x 2 [m]: from the robot's position at the last (re)plan to the goal."""
        return self.planner.plan_xy_m

    @property
    def cycles(self):
        # type: () -> List[PlanningCycle]
        """Every planning cycle published so far (empty unless record_cycles)."""
        return self.planner.cycles

    @property
    def latencies_s(self):
        # type: () -> List[float]
        """e2e latency of every planning cycle published so far [s]."""
        return self.planner.latencies_s

    @property
    def last_latency_s(self):
        # type: () -> float
        """e2e latency of the most recently published planning cycle [s] (nan before the first)."""
        return self.planner.last_latency_s

    @property
    def cycle_scan_stamp_s(self):
        # type: () -> float
        """Scan stamp of the planning cycle in progress [s] (its cmd_vel comes at next_cmd_stamp_s)."""
        return self.planner.scan_stamp_s

    @property
    def next_cmd_stamp_s(self):
        # type: () -> float
        """When the cycle in progress publishes its cmd_vel [s], at the current frequency (inf once done).

        A frequency change rescales it, so read it again after set_cpu_frequency().
        """
        return math.inf if self._done else self.planner.cmd_stamp_s

    # ================================================================== state: energy
    @property
    def true_energy_j(self):
        # type: () -> float
        """Energy drawn by all rails since the start [J] (ground truth, no noise)."""
        return self.rails.total_j

    def true_rail_energy_j(self):
        # type: () -> Dict[str, float]
        return self.rails.rail_energy_j(self._time_s)

    def true_rail_power_w(self):
        # type: () -> Dict[str, float]
        """Instantaneous true power of each rail [W]."""
        return self.rails.rail_power_w(self._time_s)

    @property
    def true_power_w(self):
        # type: () -> float
        """Instantaneous true total power [W]."""
        return self.rails.power_w(self._time_s)

    def measured_rail_power_w(self):
        # type: () -> Dict[str, float]
        """Rail readings [W]: each rail's mean true power over the last step() plus sensor noise.

        Before any step, after a zero-length one or once the run is over, the instantaneous true power
        is read instead. The noise comes from its own seeded stream: reading never perturbs the simulation.
        """
        means_w = self.rails.window_mean_w
        return self._noise.apply(means_w if means_w is not None else self.true_rail_power_w())

    # ================================================================== events
    def _start_cycle(self):
        self.planner.start_cycle(self._time_s, self._travelled_m, self.drive.speed_mps, self._f_hz,
                                 self._s_max_mps)

    def _publish(self):
        self.drive.command(self.planner.publish(self._time_s), self._time_s)
        self.planner.announce(self._time_s, self._f_hz, self._s_max_mps)
        self._start_cycle()

    def _next_event_s(self, until_s, ramp_left_s):
        # type: (float, float) -> float
        """The first of until_s and every event ahead (the drive's changing by itself after ramp_left_s)."""
        params = self.params
        return min(until_s, self.planner.cmd_stamp_s, self._time_s + ramp_left_s, params.max_duration_s,
                   self._progress_stamp_s + params.stuck_timeout_s, self.drive.next_event_s(self._time_s))

    def _advance(self, until_s):
        """Integrate up to the next event (or until_s) and handle what happens there."""
        now_s = self._time_s
        speed_mps = self.drive.speed_mps
        accel_mps2, ramp_left_s = self.drive.acceleration()
        tau_s = max(self._next_event_s(until_s, ramp_left_s) - now_s, 0.0)
        distance_m = speed_mps * tau_s + 0.5 * accel_mps2 * tau_s * tau_s
        reached_goal = self._travelled_m + distance_m >= self._goal_arc_m
        if reached_goal:
            tau_s = time_to_cover_s(self._goal_arc_m - self._travelled_m, speed_mps, accel_mps2, tau_s)
            distance_m = self._goal_arc_m - self._travelled_m
        self.rails.add_static(tau_s)
        self.drive.move(now_s, tau_s, accel_mps2, ramp_left_s, distance_m)
        self._time_s = now_s + tau_s
        self._travelled_m += distance_m
        if self._travelled_m - self._progress_m > _PROGRESS_M:
            self._progress_m, self._progress_stamp_s = self._travelled_m, self._time_s
        if reached_goal:
            self._finish(None)
        else:
            self._handle_events()

    def _handle_events(self):
        params = self.params
        now_s = self._time_s
        self.drive.handle_events(now_s)
        if now_s >= self.planner.cmd_stamp_s - EVENT_TOLERANCE_S:
            self._publish()
        if now_s >= params.max_duration_s - EVENT_TOLERANCE_S:
            self._finish(FAILURE_TIMEOUT)
        elif now_s >= self._progress_stamp_s + params.stuck_timeout_s - EVENT_TOLERANCE_S:
            self._finish(FAILURE_STUCK)

    def _finish(self, failure):
        self._done = True
        self._failure_reason = failure
        if failure is None:
            self.drive.halt()
        self.rails.sync(self._time_s)
