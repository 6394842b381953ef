"""The rest of the plan coloured by the energy it is predicted to take, against what the budget has left.

For RViz (ros.robot.markers): along the remaining plan, the predicted cumulative energy at the pair in
force (its calibrated J/m x metres from the robot) as a fraction of E_avail = E_b - E_consumed. Green
where little of E_avail is spent, yellow as it nears E_avail, red from where the budget would run out;
that point is where a task that keeps the pair overruns. ROS-free: numpy only.
"""
import math
from typing import List, Optional, Sequence, Tuple

import numpy as np

GREEN = (0.0, 1.0, 0.0)
YELLOW = (1.0, 1.0, 0.0)
RED = (1.0, 0.0, 0.0)
GREY = (0.6, 0.6, 0.6)   # no prediction (no pair in force, or no budget left to compare with)


def plan_tail(points_xy, remaining_m):
    # type: (Sequence[Tuple[float, float]], float) -> np.ndarray
    """The last remaining_m of the polyline (N x 2), starting at the interpolated point that far from
    its end; the whole polyline when it is shorter."""
    points = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    if len(points) < 2 or not math.isfinite(remaining_m):
        return points
    steps = np.hypot(np.diff(points[:, 0]), np.diff(points[:, 1]))
    from_end_m = np.concatenate([np.cumsum(steps[::-1])[::-1], [0.0]])  # arc from each point to the end
    remaining_m = max(0.0, float(remaining_m))
    if remaining_m >= from_end_m[0]:
        return points
    first = int(np.flatnonzero(from_end_m > remaining_m)[-1])  # the last point still behind the cut
    segment_m = from_end_m[first] - from_end_m[first + 1]
    fraction = (from_end_m[first] - remaining_m) / segment_m if segment_m > 0.0 else 1.0
    start = points[first] + fraction * (points[first + 1] - points[first])
    return np.vstack([start, points[first + 1:]])


def cumulative_fractions(tail_xy, j_per_m, available_j):
    # type: (np.ndarray, Optional[float], float) -> Optional[np.ndarray]
    """Predicted energy from the robot to each tail point / E_avail; None without a J/m; +inf at every
    point past the first when nothing is left (E_avail <= 0)."""
    if j_per_m is None or not math.isfinite(j_per_m) or not math.isfinite(available_j) or len(tail_xy) == 0:
        return None
    steps = np.hypot(np.diff(tail_xy[:, 0]), np.diff(tail_xy[:, 1]))
    energy_j = np.concatenate([[0.0], np.cumsum(steps)]) * j_per_m
    if available_j <= 0.0:
        return np.where(energy_j > 0.0, math.inf, 0.0)
    return energy_j / available_j


def colour_of(fraction):
    # type: (float) -> Tuple[float, float, float]
    """Green (0) -> yellow (1) over the budget left, red beyond it."""
    if not fraction <= 1.0:
        return RED
    weight = max(0.0, fraction)
    return (weight, 1.0, 0.0)


def colours(fractions, count):
    # type: (Optional[np.ndarray], int) -> List[Tuple[float, float, float]]
    if fractions is None:
        return [GREY] * count
    return [colour_of(float(value)) for value in fractions]


def run_out_point(tail_xy, fractions):
    # type: (np.ndarray, Optional[np.ndarray]) -> Optional[Tuple[float, float]]
    """Where the predicted energy reaches E_avail along the tail; None when it does not."""
    if fractions is None or len(tail_xy) < 2 or fractions[-1] <= 1.0:
        return None
    index = int(np.flatnonzero(fractions > 1.0)[0])  # >= 1: the robot's own point is 0
    low, high = fractions[index - 1], fractions[index]
    weight = (1.0 - low) / (high - low) if math.isfinite(high) else 0.0
    point = tail_xy[index - 1] + weight * (tail_xy[index] - tail_xy[index - 1])
    return float(point[0]), float(point[1])
