"""Remaining distance d_r along the global plan.

move_base reports no remaining distance, so it is the plan's length from the point on the plan nearest
to the robot to the plan's end. The plan is replaced whenever move_base replans; NavfnROS publishes each
plan twice, back to back, so set_plan is idempotent and cheap for a repeat.

The nearest point is searched in an arc-length window around the last one, and among near-equal
candidates the one nearer along the plan to the last progress wins (a plan that passes near itself, out
and back, must not make d_r jump); when the robot is far from that window, the whole plan is searched.
"""
import math
from typing import Optional, Sequence, Tuple

import numpy as np

WINDOW_BEHIND_M = 2.0
WINDOW_AHEAD_M = 10.0
LOST_TRACK_M = 2.0
MIN_SEGMENT_M = 1e-9
ARC_WEIGHT = 0.1  # metres of lateral offset one metre along the plan is worth, in the nearest search


def polyline_length_m(points_xy):
    # type: (Sequence[Tuple[float, float]]) -> float
    points = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    if len(points) < 2:
        return 0.0
    return float(np.sum(np.hypot(np.diff(points[:, 0]), np.diff(points[:, 1]))))


def plan_ends_at(end_xy, goal_xy, tolerance_m):
    # type: (Tuple[float, float], Tuple[float, float], float) -> bool
    """A plan whose last point is within tolerance_m of the goal is a plan to that goal (a make_plan
    query's plan, or the previous task's, ends elsewhere)."""
    return math.hypot(end_xy[0] - goal_xy[0], end_xy[1] - goal_xy[1]) <= tolerance_m


class PlanTracker(object):
    """Holds the current plan and answers d_r for a pose."""

    def __init__(self):
        self._points = None  # type: Optional[np.ndarray]
        self._cumulative_m = None  # type: Optional[np.ndarray]
        self._progress_m = None  # type: Optional[float]
        self.plan_count = 0  # distinct plans received

    @property
    def has_plan(self):
        # type: () -> bool
        return self._points is not None

    @property
    def plan_length_m(self):
        # type: () -> float
        return 0.0 if self._cumulative_m is None else float(self._cumulative_m[-1])

    def clear(self):
        self._points = None
        self._cumulative_m = None
        self._progress_m = None

    def set_plan(self, points_xy):
        # type: (Sequence[Tuple[float, float]]) -> bool
        """Replace the plan; returns False for an empty plan (ignored) or a repeat of the current one."""
        points = np.asarray(points_xy, dtype=float).reshape(-1, 2)
        if len(points) == 0 or not np.all(np.isfinite(points)):
            return False
        if self._points is not None and points.shape == self._points.shape and np.array_equal(points, self._points):
            return False
        if len(points) == 1:
            points = np.vstack([points, points])
        steps = np.hypot(np.diff(points[:, 0]), np.diff(points[:, 1]))
        self._points = points
        self._cumulative_m = np.concatenate([[0.0], np.cumsum(steps)])
        # move_base plans start at the robot: search near the start first.
        self._progress_m = 0.0
        self.plan_count += 1
        return True

    def remaining_distance_m(self, x_m, y_m):
        # type: (float, float) -> Optional[float]
        """d_r from the pose (x_m, y_m) in the plan's frame; None without a plan."""
        if self._points is None or not (math.isfinite(x_m) and math.isfinite(y_m)):
            return None
        whole = (0.0, self.plan_length_m)
        window = whole
        if self._progress_m is not None:
            window = (self._progress_m - WINDOW_BEHIND_M, self._progress_m + WINDOW_AHEAD_M)
        progress_m, offset_m = self._project(x_m, y_m, window)
        if offset_m > LOST_TRACK_M and window != whole:
            progress_m, offset_m = self._project(x_m, y_m, whole)
        self._progress_m = progress_m
        return max(0.0, self.plan_length_m - progress_m)

    def _project(self, x_m, y_m, window):
        # type: (float, float, Tuple[float, float]) -> Tuple[float, float]
        """Arc length of the nearest plan point whose arc length lies in window, and the distance to it."""
        points, cumulative_m = self._points, self._cumulative_m
        assert points is not None and cumulative_m is not None, 'projecting onto no plan'
        low_m = max(0.0, window[0])
        high_m = min(self.plan_length_m, window[1])
        starts_m = cumulative_m[:-1]
        ends_m = cumulative_m[1:]
        # Segments overlapping the window (a slice: the arc lengths ascend); a segment is cut to the part
        # inside it.
        first = int(np.searchsorted(ends_m, low_m, 'left'))
        stop = int(np.searchsorted(starts_m, high_m, 'right'))
        if stop <= first:
            first, stop = len(starts_m) - 1, len(starts_m)
        seg_start_m = starts_m[first:stop]
        seg_len_m = ends_m[first:stop] - seg_start_m
        a = points[first:stop]
        seg = points[first + 1:stop + 1] - a
        rel = np.array([x_m, y_m]) - a
        # Segments shorter than MIN_SEGMENT_M are points: projecting on them would divide by ~0.
        real = seg_len_m > MIN_SEGMENT_M
        safe_len_m = np.where(real, seg_len_m, 1.0)
        fraction = np.where(real, np.einsum('ij,ij->i', rel, seg) / safe_len_m ** 2, 0.0)
        low_fraction = np.where(real, (low_m - seg_start_m) / safe_len_m, 0.0)
        high_fraction = np.where(real, (high_m - seg_start_m) / safe_len_m, 1.0)
        fraction = np.clip(fraction, np.clip(low_fraction, 0.0, 1.0), np.clip(high_fraction, 0.0, 1.0))
        nearest = a + seg * fraction[:, None]
        dist = np.hypot(nearest[:, 0] - x_m, nearest[:, 1] - y_m)
        arc_m = seg_start_m + fraction * seg_len_m
        cost = dist
        if self._progress_m is not None:
            # Of two nearly equally near legs, the one closer along the plan to the last progress wins.
            cost = dist + ARC_WEIGHT * np.abs(arc_m - self._progress_m)
        k = int(np.argmin(cost))
        return float(arc_m[k]), float(dist[k])


class OdometerFromPoses(object):
    """Distance travelled, summed from successive poses; jumps larger than max_step_m (localisation
    corrections, a teleported sim) are not counted as travel."""

    def __init__(self, max_step_m=5.0):
        self.max_step_m = float(max_step_m)
        self.travelled_m = 0.0
        self._last = None  # type: Optional[Tuple[float, float]]

    def reset(self):
        self.travelled_m = 0.0
        self._last = None

    def add_pose(self, x_m, y_m):
        # type: (float, float) -> None
        if not (math.isfinite(x_m) and math.isfinite(y_m)):
            return
        if self._last is not None:
            step = math.hypot(x_m - self._last[0], y_m - self._last[1])
            if step <= self.max_step_m:
                self.travelled_m += step
        self._last = (x_m, y_m)
