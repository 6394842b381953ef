"""Named routes through the simulated map, and each seed's unknown obstacles.

A Route is the initial global plan (a polyline from start to goal through the known map) plus the map's
obstacles near it (circles; where the route passes close to one, the local planner slows down). PT, QU and
RS stand for the paper's simulated paths (shorter to longer, less to more clutter: RS < PT < QU);
'profiling' is a long loop with long straights, used for the (f, s_max) sweep.

unknown_obstacles(route, seed) are obstacles absent from the map, placed on the route: when the robot
comes near one the global planner replans around it (a detour: longer plan, sharper turns, a slow pass).
They depend only on (route name, seed), never on the pair a controller picks, so runs of different
controllers on one seed meet the same obstacles.
"""
import collections
import math
import random
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

Obstacle = collections.namedtuple('Obstacle', 'x_m y_m radius_m')
Obstacle.__doc__ = 'A circular obstacle of the map (known: the initial plan already avoids it).'

UnknownObstacle = collections.namedtuple(
    'UnknownObstacle',
    'x_m y_m radius_m route_arc_m side kind offset_m ramp_m half_pass_m window_start_m window_end_m')
UnknownObstacle.__doc__ = """An obstacle absent from the map, sitting on the route.

route_arc_m: its centre's arc position along the route; side: +1 (detour to the left) or -1;
kind: 'local' (a box beside the path: short sidestep) or 'blocking' (the corridor is blocked: a long
detour offset_m to the side). The detour leaves the route at window_start_m, runs ramp_m forward while
moving offset_m sideways, passes the obstacle over 2 * half_pass_m and rejoins the route at window_end_m.
"""

KIND_LOCAL = 'local'
KIND_BLOCKING = 'blocking'


class UnknownRouteError(KeyError):
    """get_route() was given a name that is not a route; the message lists the names."""

    def __str__(self):
        return str(self.args[0]) if self.args else ''


class Route(object):
    """A named initial plan (waypoints_xy_m, N x 2 [m]) with the known obstacles near it."""

    def __init__(self, name, waypoints_xy_m, known_obstacles=(), max_unknown_obstacles=9, description=''):
        # type: (str, Sequence[Sequence[float]], Sequence[Obstacle], int, str) -> None
        points = np.asarray(waypoints_xy_m, dtype=float)
        if points.ndim != 2 or points.shape[1] != 2 or len(points) < 2 or not np.all(np.isfinite(points)):
            raise ValueError('Route %r: waypoints_xy_m must be a finite N x 2 array with N >= 2' % name)
        steps = np.hypot(np.diff(points[:, 0]), np.diff(points[:, 1]))
        if np.any(steps <= 0.0):
            raise ValueError('Route %r: repeated waypoint' % name)
        self.name = name
        self.waypoints_xy_m = points
        self.waypoints_xy_m.setflags(write=False)
        self.known_obstacles = tuple(Obstacle(*map(float, obstacle)) for obstacle in known_obstacles)
        self.max_unknown_obstacles = int(max_unknown_obstacles)
        self.description = description
        self.segment_lengths_m = tuple(float(step) for step in steps)
        self.length_m = float(sum(self.segment_lengths_m))

    def __repr__(self):
        return 'Route(%r, %.1f m, %d waypoints, %d known obstacles)' % (
            self.name, self.length_m, len(self.waypoints_xy_m), len(self.known_obstacles))

    def clutter_per_100m(self):
        # type: () -> float
        """Known obstacles per 100 m of route: how cluttered the route is."""
        return 100.0 * len(self.known_obstacles) / self.length_m


# ------------------------------------------------------------------------------------------ map clutter
def _point_at(waypoints, arc_m):
    # type: (np.ndarray, float) -> Tuple[float, float, float, float]
    """(x, y, unit direction x, unit direction y) at arc_m along the polyline."""
    for (x0, y0), (x1, y1) in zip(waypoints[:-1], waypoints[1:]):
        length = math.hypot(x1 - x0, y1 - y0)
        if arc_m <= length:
            ux, uy = (x1 - x0) / length, (y1 - y0) / length
            return x0 + ux * arc_m, y0 + uy * arc_m, ux, uy
        arc_m -= length
    x0, y0 = waypoints[-2]
    x1, y1 = waypoints[-1]
    length = math.hypot(x1 - x0, y1 - y0)
    return float(x1), float(y1), (x1 - x0) / length, (y1 - y0) / length


def _clutter(waypoints, count, name):
    # type: (Sequence[Sequence[float]], int, str) -> List[Obstacle]
    """count fixed map obstacles beside the route (chairs, bins, shelves), 0.35-1.0 m clear of it.

    Generated once, from the route's name only: they are part of the map.
    """
    points = np.asarray(waypoints, dtype=float)
    length = float(np.sum(np.hypot(np.diff(points[:, 0]), np.diff(points[:, 1]))))
    rng = random.Random('map-clutter:%s' % name)
    obstacles = []
    for index in range(count):
        arc = length * (index + rng.uniform(0.2, 0.8)) / count
        x, y, ux, uy = _point_at(points, arc)
        radius = rng.uniform(0.2, 0.45)
        side = rng.choice((-1.0, 1.0))
        offset = radius + rng.uniform(0.35, 1.0)
        obstacles.append(Obstacle(round(x - side * uy * offset, 3), round(y + side * ux * offset, 3),
                                  round(radius, 3)))
    return obstacles


def _doorway(x_m, y_m, horizontal, half_width_m=1.0, post_radius_m=0.3):
    # type: (float, float, bool, float, float) -> List[Obstacle]
    """Two posts either side of the route at (x_m, y_m): a door the robot passes slowly."""
    if horizontal:  # route runs along x: posts above and below
        return [Obstacle(x_m, y_m + half_width_m, post_radius_m), Obstacle(x_m, y_m - half_width_m, post_radius_m)]
    return [Obstacle(x_m + half_width_m, y_m, post_radius_m), Obstacle(x_m - half_width_m, y_m, post_radius_m)]


def _corridor(x_from_m, x_to_m, y_m, half_width_m=1.1, spacing_m=1.0, post_radius_m=0.25):
    # type: (float, float, float, float, float, float) -> List[Obstacle]
    """Posts (shelves, parked carts) lining both sides of the route along y = y_m: a long slow section."""
    count = int(round(abs(x_to_m - x_from_m) / spacing_m)) + 1
    step = (x_to_m - x_from_m) / (count - 1)
    return [Obstacle(x_from_m + index * step, y_m + side * half_width_m, post_radius_m)
            for index in range(count) for side in (-1.0, 1.0)]


_PROFILING_XY = [(0.0, 0.0), (60.0, 0.0), (60.0, 14.0), (0.0, 14.0)]
_RS_XY = [(49.0, 2.0), (30.0, 2.0), (30.0, 12.0), (12.0, 12.0), (12.0, 20.0), (-4.0, 20.0)]
_PT_XY = [(-6.0, 30.0), (14.0, 30.0), (14.0, 22.0), (30.0, 22.0), (30.0, 30.0), (44.0, 30.0), (44.0, 12.0)]
_QU_XY = [(4.0, 1.5), (4.0, 16.0), (20.0, 16.0), (20.0, 6.0), (36.0, 6.0), (36.0, 18.0), (48.0, 18.0),
          (48.0, 28.0)]

ROUTES = collections.OrderedDict((route.name, route) for route in (
    Route('profiling', _PROFILING_XY, _corridor(20.0, 40.0, 0.0) + _doorway(30.0, 14.0, True),
          max_unknown_obstacles=0,
          description='long loop: 2 corners, a 20 m cluttered corridor, a door, no unknown obstacles: '
                      'the sweep route'),
    Route('RS', _RS_XY, _clutter(_RS_XY, 4, 'RS') + _doorway(21.0, 12.0, True), max_unknown_obstacles=9,
          description='shortest, least cluttered'),
    Route('PT', _PT_XY, _clutter(_PT_XY, 8, 'PT') + _doorway(22.0, 22.0, True), max_unknown_obstacles=9,
          description='medium length, medium clutter, 5 corners'),
    Route('QU', _QU_XY, _clutter(_QU_XY, 14, 'QU') + _doorway(12.0, 16.0, True) + _doorway(42.0, 18.0, True),
          max_unknown_obstacles=9, description='longest, most cluttered, 6 corners'),
))  # type: Dict[str, Route]

EVALUATION_ROUTES = ('PT', 'QU', 'RS')


def get_route(name):
    # type: (Union[str, Route]) -> Route
    """The route called name (a Route passes through); UnknownRouteError lists the known names."""
    if isinstance(name, Route):
        return name
    try:
        return ROUTES[name]
    except (KeyError, TypeError):
        raise UnknownRouteError('unknown route %r; known routes: %s' % (name, ', '.join(ROUTES)))


# ------------------------------------------------------------------------------------ unknown obstacles
_START_CLEAR_M = 6.0       # no detour window starts this close to the start (detection needs room) ...
_GOAL_CLEAR_M = 3.0        # ... or ends this close to the goal
_CORNER_CLEAR_M = 1.0      # windows stay on one straight segment, this far from its ends
_WINDOW_GAP_M = 3.0        # free route between two detour windows
_PLACEMENT_TRIES = 40


def _draw_obstacle_shape(rng):
    # type: (random.Random) -> Tuple[str, float, float, float, float]
    """(kind, radius, offset, ramp, half_pass) of one unknown obstacle."""
    if rng.random() < 0.25:
        radius = rng.uniform(0.5, 0.9)
        return KIND_BLOCKING, radius, rng.uniform(3.0, 6.0), rng.uniform(0.5, 1.0), radius + 0.6
    radius = rng.uniform(0.2, 0.5)
    return KIND_LOCAL, radius, radius + rng.uniform(0.55, 0.85), rng.uniform(1.2, 1.8), radius + 0.3


def _segment_of(route, arc_m):
    # type: (Route, float) -> Tuple[int, float]
    """(segment index, arc at its start)."""
    start = 0.0
    for index, length in enumerate(route.segment_lengths_m):
        if arc_m < start + length:
            return index, start
        start += length
    return len(route.segment_lengths_m) - 1, start - route.segment_lengths_m[-1]


def unknown_obstacles(route, seed, count=None):
    # type: (Union[str, Route], int, Optional[int]) -> List[UnknownObstacle]
    """The obstacles absent from the map that seed puts on route, sorted along it.

    count: how many to place (default: drawn from 0..route.max_unknown_obstacles by the seed). Depends
    only on (route name, seed, count). An obstacle that finds no room (after a few tries) is dropped.
    """
    route = get_route(route)
    rng = random.Random('unknown-obstacles:%s:%d' % (route.name, int(seed)))
    wanted = rng.randint(0, route.max_unknown_obstacles) if count is None else int(count)
    windows = []  # type: List[Tuple[float, float]]
    placed = []
    for _ in range(wanted):
        kind, radius, offset, ramp, half_pass = _draw_obstacle_shape(rng)
        side = rng.choice((-1, 1))
        half_window = ramp + half_pass
        for _try in range(_PLACEMENT_TRIES):
            arc = rng.uniform(_START_CLEAR_M + half_window, route.length_m - _GOAL_CLEAR_M - half_window)
            index, segment_start = _segment_of(route, arc)
            segment_end = segment_start + route.segment_lengths_m[index]
            start, end = arc - half_window, arc + half_window
            if start < segment_start + _CORNER_CLEAR_M or end > segment_end - _CORNER_CLEAR_M:
                continue
            if any(start < other_end + _WINDOW_GAP_M and end > other_start - _WINDOW_GAP_M
                   for other_start, other_end in windows):
                continue
            x, y, _ux, _uy = _point_at(route.waypoints_xy_m, arc)
            windows.append((start, end))
            placed.append(UnknownObstacle(x, y, radius, arc, side, kind, offset, ramp, half_pass, start, end))
            break
    placed.sort(key=lambda obstacle: obstacle.route_arc_m)
    return placed
