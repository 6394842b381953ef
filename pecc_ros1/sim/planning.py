"""The simulated AGR's planning loop (move_base + DWA): back-to-back cycles and obstacle detection.

A cycle starts with a scan at scan_stamp_s, picks a speed from the state at that moment (the speed cap,
the braking distance to the next slow section of the course, the goal) and publishes it as cmd_vel one
e2e latency later (pecc_ros1.sim.compute, with seeded jitter); the next cycle starts at once. A new cap
is read at the next cycle start; a new CPU frequency rescales the rest of the cycle in progress.

Detection: an unknown obstacle is seen detection_range_m before its detour starts (at a cycle start);
the plan then grows and plan_version increases. The planner knows where the robot is only through the
arguments of its calls: the robot's motion is the drive's (pecc_ros1.sim.drive).
"""
import collections
import math
import random
from typing import Callable, List, Optional, Tuple

import numpy as np

from pecc_ros1.sim import compute
from pecc_ros1.sim.course import Course
from pecc_ros1.sim.params import SimParams

PlanningCycle = collections.namedtuple(
    'PlanningCycle', 'index scan_stamp_s cmd_stamp_s latency_s cmd_speed_mps cmd_yaw_rate_radps f_hz s_max_mps')
PlanningCycle.__doc__ = """One planning cycle: the scan it used (scan_stamp_s), when its cmd_vel was
published (cmd_stamp_s), latency_s = cmd_stamp_s - scan_stamp_s, the commanded forward speed and yaw
rate, and the (f_hz, s_max_mps) it ran with (as at its publication)."""


class Planner(object):
    """The planning cycle in progress, the latencies so far, and the global plan with its version."""

    def __init__(self, course, params, record_cycles=True):
        # type: (Course, SimParams, bool) -> None
        """record_cycles: keep every PlanningCycle in self.cycles (listeners are called either way)."""
        self.course = course
        self.params = params
        self._jitter_rng = random.Random('latency-jitter:%s:%d' % (course.route.name, course.seed))
        self._record = bool(record_cycles)
        self.cycles = []  # type: List[PlanningCycle]
        self._listeners = []  # type: List[Callable[[PlanningCycle], None]]
        self.latencies_s = []  # type: List[float]
        self.last_latency_s = math.nan
        self.scan_stamp_s = 0.0          # the scan of the cycle in progress
        self.cmd_stamp_s = 0.0           # when the cycle in progress publishes its cmd_vel
        self._cmd_speed_mps = 0.0
        self._cmd_yaw_rate_radps = 0.0
        self._limit_index = 0            # first speed limit not yet passed
        self._corner_index = 0           # first corner not yet passed
        self._detected_count = 0         # unknown obstacles detected so far
        self.plan_version = 1
        self._plan_start_m = 0.0         # course arc of the robot at the last (re)plan
        self._plan_xy_m = None  # type: Optional[np.ndarray]

    def add_listener(self, callback):
        # type: (Callable[[PlanningCycle], None]) -> None
        self._listeners.append(callback)

    # ------------------------------------------------------------------ the cycle
    def start_cycle(self, now_s, travelled_m, speed_mps, f_hz, s_max_mps):
        # type: (float, float, float, float, float) -> None
        """A scan at now_s with the robot travelled_m along the course at speed_mps, at (f_hz, s_max_mps)."""
        params = self.params
        self.scan_stamp_s = now_s
        self._detect(travelled_m)
        self._cmd_speed_mps, self._cmd_yaw_rate_radps = self._command(travelled_m, speed_mps, s_max_mps)
        latency_s = compute.nominal_latency_s(f_hz, s_max_mps, params)
        jitter = self._jitter_rng.gauss(0.0, params.latency_jitter_rel)
        limit = 3.0 * params.latency_jitter_rel
        latency_s *= 1.0 + min(max(jitter, -limit), limit)
        self.cmd_stamp_s = now_s + max(latency_s, params.controller_period_s)

    def rescale(self, now_s, old_f_hz, new_f_hz):
        # type: (float, float, float) -> None
        """The CPU frequency changes at now_s: the rest of the cycle in progress runs at new_f_hz."""
        if self.cmd_stamp_s > now_s:
            self.cmd_stamp_s = now_s + (self.cmd_stamp_s - now_s) * old_f_hz / new_f_hz

    def publish(self, now_s):
        # type: (float) -> float
        """The cycle's cmd_vel goes out at now_s: its latency is recorded; the commanded speed [m/s]."""
        latency_s = now_s - self.scan_stamp_s
        self.last_latency_s = latency_s
        self.latencies_s.append(latency_s)
        return self._cmd_speed_mps

    def announce(self, now_s, f_hz, s_max_mps):
        # type: (float, float, float) -> None
        """Record the cycle just published and tell the listeners."""
        if not (self._record or self._listeners):
            return
        cycle = PlanningCycle(len(self.latencies_s) - 1, self.scan_stamp_s, now_s, self.last_latency_s,
                              self._cmd_speed_mps, self._cmd_yaw_rate_radps, f_hz, s_max_mps)
        if self._record:
            self.cycles.append(cycle)
        for listener in self._listeners:
            listener(cycle)

    # ------------------------------------------------------------------ the plan
    @property
    def plan_xy_m(self):
        # type: () -> np.ndarray
        """The current global plan, N x 2 [m]: from the robot's position at the last (re)plan to the goal."""
        if self._plan_xy_m is None:
            points = np.asarray(self.course.plan_points(self._plan_start_m, self._detected_count), dtype=float)
            points.setflags(write=False)
            self._plan_xy_m = points
        return self._plan_xy_m

    def _detect(self, travelled_m):
        """Replan around every unknown obstacle whose detour starts within detection_range_m."""
        starts_m = self.course.window_start_m
        seen = self._detected_count
        while seen < len(starts_m) and travelled_m >= starts_m[seen] - self.params.detection_range_m:
            seen += 1
        if seen != self._detected_count:
            self._detected_count = seen
            self.plan_version += 1
            self._plan_start_m = travelled_m
            self._plan_xy_m = None

    # ------------------------------------------------------------------ the command
    def _command(self, travelled_m, speed_mps, s_max_mps):
        # type: (float, float, float) -> Tuple[float, float]
        """(speed, yaw rate) the planner commands from the state at the scan."""
        params = self.params
        decel2_mps2 = 2.0 * params.plan_decel_mps2
        look_m = travelled_m + speed_mps * params.lookahead_s
        cmd_mps = min(s_max_mps, math.sqrt(decel2_mps2 * max(self.course.length_m - look_m, 0.0)))
        cmd_mps = min(cmd_mps, self._limits_ahead_mps(travelled_m, look_m, s_max_mps))
        cmd_mps = max(cmd_mps, min(params.min_vel_trans_mps, s_max_mps))
        return cmd_mps, cmd_mps * self._curvature_at(travelled_m, look_m)

    def _limits_ahead_mps(self, travelled_m, look_m, s_max_mps):
        # type: (float, float, float) -> float
        """The fastest speed at look_m that can still brake to every speed limit within reach (inf: none)."""
        course = self.course
        starts_m, ends_m, limits_mps = course.limit_start_m, course.limit_end_m, course.limit_mps
        count = len(starts_m)
        index = self._limit_index
        while index < count and ends_m[index] <= travelled_m:
            index += 1
        self._limit_index = index
        decel2_mps2 = 2.0 * self.params.plan_decel_mps2
        reach_m = s_max_mps * s_max_mps / decel2_mps2
        speed_mps = math.inf
        while index < count and starts_m[index] - look_m < reach_m:
            gap_m = starts_m[index] - look_m
            limit_mps = limits_mps[index]
            speed_mps = min(speed_mps, limit_mps if gap_m <= 0.0 else math.sqrt(limit_mps * limit_mps
                                                                                 + decel2_mps2 * gap_m))
            index += 1
        return speed_mps

    def _curvature_at(self, travelled_m, arc_m):
        # type: (float, float) -> float
        """Curvature [1/m] of the course at arc_m: a corner's turn spread over turn_length_m."""
        corners = self.course.corners
        half_m = self.params.turn_length_m / 2.0
        index = self._corner_index
        while index < len(corners) and corners[index][0] + half_m < travelled_m:
            index += 1
        self._corner_index = index
        while index < len(corners) and corners[index][0] - half_m <= arc_m:
            if abs(corners[index][0] - arc_m) < half_m:
                return corners[index][1] / self.params.turn_length_m
            index += 1
        return 0.0
