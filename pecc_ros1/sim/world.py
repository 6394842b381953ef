"""A route as a world the real navigation stack can plan through: walls, the map, and what the map lacks.

A World is one (route, seed) laid out on an occupancy grid, for the simulated AGR under the real
move_base (pecc_ros1.sim.cmd_vel_robot):
- free space is a corridor corridor_half_width_m either side of the route, plus the same corridor around
  each of the seed's detours (pecc_ros1.sim.course), so the planner has a way around every unknown
  obstacle; everything else is wall;
- the map (map_occupied, what /map or map_server carries) holds the walls and the route's known
  obstacles (circles);
- the truth (truth_occupied, what the lidar sees and the robot bumps into) adds the seed's unknown
  obstacles: a 'local' one is its circle, a 'blocking' one a band across the whole corridor, so only its
  detour leads on; blocked_at_m adds a band across the corridor with no way around (the goal cannot be
  reached: move_base aborts).

Cells are resolution_m square, row-major from the grid's origin (x to the right, y up, as a ROS
OccupancyGrid). scan_ranges_m() marches each beam through the truth in half-cell steps.
"""
import math
from typing import List, Optional, Sequence, Tuple, Union

import numpy as np

from pecc_ros1.sim.course import get_course
from pecc_ros1.sim.params import DEFAULT_PARAMS, SimParams
from pecc_ros1.sim.routes import KIND_BLOCKING, Route, get_route

DEFAULT_CORRIDOR_HALF_WIDTH_M = 1.5
DEFAULT_RESOLUTION_M = 0.1
_MARGIN_M = 1.0           # wall beyond the corridor's edge, inside the grid
OCCUPIED = 100            # ROS OccupancyGrid values
FREE = 0


def _segments(points_xy):
    # type: (Union[np.ndarray, Sequence[Sequence[float]]]) -> np.ndarray
    points = np.asarray(points_xy, dtype=float)
    return np.hstack([points[:-1], points[1:]])


def _distance_to_segments(xs, ys, segments):
    # type: (np.ndarray, np.ndarray, np.ndarray) -> np.ndarray
    """Distance [m] of each (xs, ys) point to the nearest of the segments (x0, y0, x1, y1)."""
    nearest = np.full(xs.shape, np.inf)
    for x0, y0, x1, y1 in segments:
        dx, dy = x1 - x0, y1 - y0
        length_sq = dx * dx + dy * dy
        along = np.clip(((xs - x0) * dx + (ys - y0) * dy) / length_sq, 0.0, 1.0)
        nearest = np.minimum(nearest, np.hypot(xs - (x0 + along * dx), ys - (y0 + along * dy)))
    return nearest


class World(object):
    """Occupancy of one (route, seed): the map's and the truth's, with a lidar and a bumper over the truth."""

    def __init__(self, route, seed, params=None, obstacle_count=None,
                 corridor_half_width_m=DEFAULT_CORRIDOR_HALF_WIDTH_M, resolution_m=DEFAULT_RESOLUTION_M,
                 blocked_at_m=None):
        # type: (Union[str, Route], int, Optional[SimParams], Optional[int], float, float, Optional[float]) -> None
        self.route = get_route(route)   # type: Route
        self.seed = int(seed)
        self.params = DEFAULT_PARAMS if params is None else params
        if not (corridor_half_width_m > 0.0 and resolution_m > 0.0):
            raise ValueError('World: corridor_half_width_m and resolution_m must be > 0')
        self.corridor_half_width_m = float(corridor_half_width_m)
        self.resolution_m = float(resolution_m)
        self.course = get_course(self.route, self.seed, self.params, obstacle_count)
        points = np.vstack([self.route.waypoints_xy_m, np.asarray(self.course.points, dtype=float)])
        reach_m = self.corridor_half_width_m + _MARGIN_M
        self.origin_xy_m = (float(points[:, 0].min() - reach_m), float(points[:, 1].min() - reach_m))
        self.width_cells = int(math.ceil((points[:, 0].max() + reach_m - self.origin_xy_m[0]) / self.resolution_m))
        self.height_cells = int(math.ceil((points[:, 1].max() + reach_m - self.origin_xy_m[1]) / self.resolution_m))
        self._xs, self._ys = self._cell_centres()
        self.map_occupied = self._walls() | self._circles(self.route.known_obstacles)
        self.truth_occupied = self.map_occupied | self._unknown_obstacles(blocked_at_m)

    # ------------------------------------------------------------------ construction
    def _cell_centres(self):
        # type: () -> Tuple[np.ndarray, np.ndarray]
        columns = self.origin_xy_m[0] + (np.arange(self.width_cells) + 0.5) * self.resolution_m
        rows = self.origin_xy_m[1] + (np.arange(self.height_cells) + 0.5) * self.resolution_m
        xs, ys = np.meshgrid(columns, rows)
        return xs, ys

    def _walls(self):
        # type: () -> np.ndarray
        corridor = np.vstack([_segments(self.route.waypoints_xy_m), _segments(self.course.points)])
        return _distance_to_segments(self._xs, self._ys, corridor) > self.corridor_half_width_m

    def _circles(self, circles_xyr):
        occupied = np.zeros(self._xs.shape, dtype=bool)
        for x_m, y_m, radius_m in circles_xyr:
            occupied |= np.hypot(self._xs - x_m, self._ys - y_m) <= radius_m
        return occupied

    def _band_across(self, arc_m, half_depth_m):
        # type: (float, float) -> np.ndarray
        """Cells across the route's corridor within half_depth_m of its arc arc_m."""
        x_m, y_m, yaw_rad = self.route_pose_at(arc_m)
        ux, uy = math.cos(yaw_rad), math.sin(yaw_rad)
        along = (self._xs - x_m) * ux + (self._ys - y_m) * uy
        across = -(self._xs - x_m) * uy + (self._ys - y_m) * ux
        return (np.abs(along) <= half_depth_m) & (np.abs(across) <= self.corridor_half_width_m + self.resolution_m)

    def _unknown_obstacles(self, blocked_at_m):
        # type: (Optional[float]) -> np.ndarray
        local = [(o.x_m, o.y_m, o.radius_m) for o in self.course.unknown if o.kind != KIND_BLOCKING]
        occupied = self._circles(local)
        for obstacle in self.course.unknown:
            if obstacle.kind == KIND_BLOCKING:
                occupied |= self._band_across(obstacle.route_arc_m, obstacle.radius_m)
        if blocked_at_m is not None:
            occupied |= self._band_across(float(blocked_at_m), 0.3)
        return occupied

    # ------------------------------------------------------------------ queries
    def route_pose_at(self, arc_m):
        # type: (float) -> Tuple[float, float, float]
        """(x, y, heading) at arc_m along the route (not the course: the map's corridor)."""
        arc_m = min(max(float(arc_m), 0.0), self.route.length_m)
        for (x0, y0), (x1, y1), length in zip(self.route.waypoints_xy_m[:-1], self.route.waypoints_xy_m[1:],
                                              self.route.segment_lengths_m):
            if arc_m <= length:
                fraction = arc_m / length
                return x0 + (x1 - x0) * fraction, y0 + (y1 - y0) * fraction, math.atan2(y1 - y0, x1 - x0)
            arc_m -= length
        (x0, y0), (x1, y1) = self.route.waypoints_xy_m[-2], self.route.waypoints_xy_m[-1]
        return float(x1), float(y1), math.atan2(y1 - y0, x1 - x0)

    def _cell_of(self, x_m, y_m):
        return (np.floor((np.asarray(x_m) - self.origin_xy_m[0]) / self.resolution_m).astype(int),
                np.floor((np.asarray(y_m) - self.origin_xy_m[1]) / self.resolution_m).astype(int))

    def truth_at(self, xs_m, ys_m):
        # type: (np.ndarray, np.ndarray) -> np.ndarray
        """True where a point is inside an obstacle or a wall (outside the grid counts as wall)."""
        columns, rows = self._cell_of(xs_m, ys_m)
        inside = (columns >= 0) & (columns < self.width_cells) & (rows >= 0) & (rows < self.height_cells)
        hit = np.ones(np.shape(columns), dtype=bool)
        hit[inside] = self.truth_occupied[rows[inside], columns[inside]]
        return hit

    def collides(self, x_m, y_m, radius_m):
        # type: (float, float, float) -> bool
        """A round footprint of radius_m at (x_m, y_m) touches an obstacle or a wall."""
        angles = np.linspace(0.0, 2.0 * math.pi, 16, endpoint=False)
        xs = np.concatenate([[x_m], x_m + radius_m * np.cos(angles)])
        ys = np.concatenate([[y_m], y_m + radius_m * np.sin(angles)])
        return bool(np.any(self.truth_at(xs, ys)))

    def scan_ranges_m(self, x_m, y_m, yaw_rad, angles_rad, range_max_m):
        # type: (float, float, float, np.ndarray, float) -> np.ndarray
        """Distance along each beam to the first occupied cell of the truth; inf where none is within
        range_max_m (REP 117: no return)."""
        step_m = 0.5 * self.resolution_m
        distances = np.arange(1, int(math.ceil(range_max_m / step_m)) + 1) * step_m
        angles = np.asarray(angles_rad, dtype=float)[:, None] + yaw_rad
        hits = self.truth_at(x_m + np.cos(angles) * distances, y_m + np.sin(angles) * distances)
        first = np.argmax(hits, axis=1)
        found = hits[np.arange(len(first)), first]
        ranges = np.where(found, distances[first] - 0.5 * step_m, np.inf)
        return np.where(ranges <= range_max_m, ranges, np.inf)

    def occupancy_values(self):
        # type: () -> List[int]
        """The map as a ROS OccupancyGrid's data: row-major from the origin, 0 free, 100 occupied."""
        return np.where(self.map_occupied, OCCUPIED, FREE).astype(np.int8).ravel().tolist()

    def write_map_server_files(self, yaml_path):
        # type: (str) -> str
        """The map as map_server's YAML + PGM (the PGM beside the YAML); returns the PGM's path."""
        pgm_path = yaml_path.rsplit('.', 1)[0] + '.pgm'
        image = np.where(self.map_occupied, 0, 254).astype(np.uint8)[::-1]   # PGM rows run top down
        with open(pgm_path, 'wb') as handle:
            handle.write(b'P5\n%d %d\n255\n' % (self.width_cells, self.height_cells))
            handle.write(image.tobytes())
        with open(yaml_path, 'w') as handle:
            handle.write('image: %s\nresolution: %.6f\norigin: [%.6f, %.6f, 0.0]\nnegate: 0\n'
                         'occupied_thresh: 0.65\nfree_thresh: 0.196\n'
                         % (pgm_path.rsplit('/', 1)[-1], self.resolution_m, self.origin_xy_m[0], self.origin_xy_m[1]))
        return pgm_path
