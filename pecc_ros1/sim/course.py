"""The path the robot actually drives on (route, seed), precomputed once and cached.

The course is the route with every unknown obstacle's detour spliced in. The robot always drives it: each
obstacle is detected (and its detour planned) before the robot reaches the detour's start, so the
robot's motion only ever uses the part of the course that is already in its plan. What the robot is
*told* (the published global plan) is the course with the not-yet-detected detours replaced by the
original route: see Course.plan_points().

Speed limits along the course come from the geometry only (not from the speed cap), as a sorted list of
disjoint intervals [start, end) of course arc with a speed limit each:
- corners: turning the plan's heading change theta over turn_length_m needs
  v <= min(turn_rate_max * turn_length / theta, sqrt(lateral_acc_max * turn_length / theta));
- obstacle zones: where the path passes within clearance_zone_m of an obstacle's surface,
  v <= zone_speed_base + zone_speed_gain * clearance (DWA's obstacle cost slows it near obstacles).
"""
import bisect
import math
from typing import Dict, List, Optional, Sequence, Set, Tuple

from pecc_ros1.sim.params import SimParams
from pecc_ros1.sim.routes import Route, unknown_obstacles

_ZONE_CHUNK_M = 0.25      # obstacle zones are evaluated in chunks this long
_NO_LIMIT_MPS = 1e9
_CACHE_SIZE = 1024
_cache = {}  # type: Dict[tuple, Course]


def _params_key(params):
    # type: (SimParams) -> tuple
    return (params.turn_rate_max_radps, params.lateral_acc_max_mps2, params.turn_length_m,
            params.clearance_zone_m, params.zone_speed_base_mps, params.zone_speed_gain_per_s)


def get_course(route, seed, params, obstacle_count=None):
    # type: (Route, int, SimParams, Optional[int]) -> Course
    """The cached course of (route, seed) for the geometry parameters of params."""
    key = (route.name, id(route), int(seed), obstacle_count, _params_key(params))
    course = _cache.get(key)
    if course is None:
        if len(_cache) >= _CACHE_SIZE:
            _cache.clear()
        course = Course(route, seed, params, obstacle_count)
        _cache[key] = course
    return course


class Course(object):
    """Geometry of one (route, seed): points, arc lengths, detour windows, speed-limit intervals."""

    def __init__(self, route, seed, params, obstacle_count=None):
        # type: (Route, int, SimParams, Optional[int]) -> None
        self.route = route
        self.seed = int(seed)
        self.unknown = unknown_obstacles(route, seed, obstacle_count)
        self.points, window_points = self._splice_detours()
        self.cum_m = [0.0]
        for (x0, y0), (x1, y1) in zip(self.points[:-1], self.points[1:]):
            self.cum_m.append(self.cum_m[-1] + math.hypot(x1 - x0, y1 - y0))
        self.length_m = self.cum_m[-1]
        # per unknown obstacle: course arc where its detour starts and the point indices inside it
        self.window_start_m = [self.cum_m[first - 1] for first, _last in window_points]
        self.window_inner = window_points
        self.headings_rad = [math.atan2(y1 - y0, x1 - x0)
                             for (x0, y0), (x1, y1) in zip(self.points[:-1], self.points[1:])]
        self.corners = self._corners(params)   # (arc, signed turn angle)
        limits = [(arc - params.turn_length_m / 2.0, arc + params.turn_length_m / 2.0,
                   _corner_speed_mps(abs(theta), params)) for arc, theta in self.corners]
        obstacles = list(route.known_obstacles) + [(o.x_m, o.y_m, o.radius_m) for o in self.unknown]
        limits.extend(self._zones(obstacles, params))
        self.limit_start_m, self.limit_end_m, self.limit_mps = _flatten(limits)

    # ------------------------------------------------------------------ construction
    def _splice_detours(self):
        # type: () -> Tuple[List[Tuple[float, float]], List[Tuple[int, int]]]
        """Route points with each detour's two offset corners inserted; index ranges of those corners."""
        waypoints = [(float(point[0]), float(point[1])) for point in self.route.waypoints_xy_m]
        by_segment = {}  # type: Dict[int, list]
        arc = 0.0
        for index, length in enumerate(self.route.segment_lengths_m):
            for obstacle in self.unknown:
                if arc <= obstacle.route_arc_m < arc + length:
                    by_segment.setdefault(index, []).append((obstacle, obstacle.route_arc_m - arc))
            arc += length
        points = [waypoints[0]]
        inner = []
        for index, length in enumerate(self.route.segment_lengths_m):
            (x0, y0), (x1, y1) = waypoints[index], waypoints[index + 1]
            ux, uy = (x1 - x0) / length, (y1 - y0) / length
            for obstacle, local in sorted(by_segment.get(index, []), key=lambda item: item[1]):
                nx, ny = -uy * obstacle.side, ux * obstacle.side
                half = obstacle.ramp_m + obstacle.half_pass_m
                for along, across in ((local - half, 0.0), (local - obstacle.half_pass_m, obstacle.offset_m),
                                      (local + obstacle.half_pass_m, obstacle.offset_m), (local + half, 0.0)):
                    points.append((x0 + ux * along + nx * across, y0 + uy * along + ny * across))
                inner.append((len(points) - 3, len(points) - 2))
            points.append((x1, y1))
        # inner is in route order because obstacles were sorted along the route
        return points, inner

    def _corners(self, params):
        # type: (SimParams) -> List[Tuple[float, float]]
        corners = []
        for index in range(1, len(self.points) - 1):
            turn = self.headings_rad[index] - self.headings_rad[index - 1]
            turn = (turn + math.pi) % (2.0 * math.pi) - math.pi
            if abs(turn) > 1e-6:
                corners.append((self.cum_m[index], turn))
        return corners

    def _zones(self, obstacles, params):
        # type: (Sequence[Tuple[float, float, float]], SimParams) -> List[Tuple[float, float, float]]
        zones = []
        for index in range(len(self.points) - 1):
            (x0, y0), (x1, y1) = self.points[index], self.points[index + 1]
            length = self.cum_m[index + 1] - self.cum_m[index]
            ux, uy = (x1 - x0) / length, (y1 - y0) / length
            for cx, cy, radius in obstacles:
                reach = radius + params.clearance_zone_m
                along = (cx - x0) * ux + (cy - y0) * uy
                across = abs(-(cx - x0) * uy + (cy - y0) * ux)
                if across >= reach or along < -reach or along > length + reach:
                    continue
                half = math.sqrt(reach * reach - across * across)
                first, last = max(0.0, along - half), min(length, along + half)
                chunk_start = first
                while chunk_start < last - 1e-9:
                    chunk_end = min(last, chunk_start + _ZONE_CHUNK_M)
                    nearest = min(max(along, chunk_start), chunk_end)
                    clearance = max(0.0, math.hypot(nearest - along, across) - radius)
                    speed = params.zone_speed_base_mps + params.zone_speed_gain_per_s * clearance
                    zones.append((self.cum_m[index] + chunk_start, self.cum_m[index] + chunk_end, speed))
                    chunk_start = chunk_end
        return zones

    # ------------------------------------------------------------------ queries
    def pose_at(self, arc_m, turn_length_m):
        # type: (float, float) -> Tuple[float, float, float]
        """(x, y, yaw) at arc_m; the heading turns linearly across each corner's turn_length_m."""
        arc_m = min(max(arc_m, 0.0), self.length_m)
        index = min(max(bisect.bisect_right(self.cum_m, arc_m) - 1, 0), len(self.points) - 2)
        (x0, y0), (x1, y1) = self.points[index], self.points[index + 1]
        length = self.cum_m[index + 1] - self.cum_m[index]
        fraction = (arc_m - self.cum_m[index]) / length
        yaw = self.headings_rad[index]
        half = turn_length_m / 2.0
        if index + 1 < len(self.points) - 1 and self.cum_m[index + 1] - arc_m < half:
            yaw += _turn(self.headings_rad[index], self.headings_rad[index + 1]) * \
                (0.5 - (self.cum_m[index + 1] - arc_m) / turn_length_m)
        elif index > 0 and arc_m - self.cum_m[index] < half:
            yaw -= _turn(self.headings_rad[index - 1], self.headings_rad[index]) * \
                (0.5 - (arc_m - self.cum_m[index]) / turn_length_m)
        yaw = (yaw + math.pi) % (2.0 * math.pi) - math.pi
        return x0 + (x1 - x0) * fraction, y0 + (y1 - y0) * fraction, yaw

    def plan_points(self, arc_m, detected):
        # type: (float, int) -> List[Tuple[float, float]]
        """The global plan from the robot at arc_m to the goal, knowing the first `detected` obstacles.

        Detours of obstacles not yet detected are left out (the plan follows the original route there).
        """
        index = min(bisect.bisect_right(self.cum_m, arc_m), len(self.points) - 1)
        hidden = set()  # type: Set[int]
        for first, last in self.window_inner[detected:]:
            hidden.update(range(first - 1, last + 2))   # the detour's 4 points: the plan runs straight
        start = self.pose_at(arc_m, 0.0)[:2]
        points = [start]
        for point_index in range(index, len(self.points)):
            if point_index not in hidden:
                points.append(self.points[point_index])
        if len(points) >= 2 and points[0] == points[1]:
            points.pop(0)
        return points


def _turn(heading_from, heading_to):
    # type: (float, float) -> float
    return (heading_to - heading_from + math.pi) % (2.0 * math.pi) - math.pi


def _corner_speed_mps(turn_rad, params):
    # type: (float, SimParams) -> float
    """Fastest speed that turns turn_rad within turn_length_m, by yaw rate and by lateral acceleration."""
    if turn_rad < 1e-6:
        return _NO_LIMIT_MPS
    by_yaw_rate = params.turn_rate_max_radps * params.turn_length_m / turn_rad
    by_lateral = math.sqrt(params.lateral_acc_max_mps2 * params.turn_length_m / turn_rad)
    return min(by_yaw_rate, by_lateral)


def _flatten(limits):
    # type: (Sequence[Tuple[float, float, float]]) -> Tuple[List[float], List[float], List[float]]
    """Overlapping (start, end, speed) limits -> disjoint sorted intervals with the least speed each."""
    limits = [item for item in limits if item[1] > item[0] and item[2] < _NO_LIMIT_MPS]
    edges = sorted(set([item[0] for item in limits] + [item[1] for item in limits]))
    starts, ends, speeds = [], [], []  # type: List[float], List[float], List[float]
    for left, right in zip(edges[:-1], edges[1:]):
        middle = 0.5 * (left + right)
        speed = min([item[2] for item in limits if item[0] <= middle < item[1]] or [_NO_LIMIT_MPS])
        if speed >= _NO_LIMIT_MPS:
            continue
        if starts and ends[-1] == left and speeds[-1] == speed:
            ends[-1] = right
        else:
            starts.append(left)
            ends.append(right)
            speeds.append(speed)
    return starts, ends, speeds
