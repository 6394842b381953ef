"""The worlds the real move_base plans through (pecc_ros1.sim.world): corridor, map, truth, lidar."""
import math
import os

import numpy as np
import pytest

from pecc_ros1.sim.routes import EVALUATION_ROUTES, KIND_BLOCKING, ROUTES
from pecc_ros1.sim.session import route_goal_xy, route_start_pose
from pecc_ros1.sim.world import OCCUPIED, World

ROBOT_RADIUS_M = 0.3


def reachable(occupied, world, start_xy, goal_xy, clearance_m=ROBOT_RADIUS_M):
    """Whether a round robot of clearance_m gets from start to goal through the free cells (flood fill)."""
    cells = int(math.ceil(clearance_m / world.resolution_m))
    blocked = occupied.copy()
    for _ in range(cells):   # grow the obstacles by the robot's radius (4-neighbour steps)
        grown = blocked.copy()
        grown[1:, :] |= blocked[:-1, :]
        grown[:-1, :] |= blocked[1:, :]
        grown[:, 1:] |= blocked[:, :-1]
        grown[:, :-1] |= blocked[:, 1:]
        blocked = grown
    free = ~blocked

    def cell(xy):
        return (int((xy[1] - world.origin_xy_m[1]) / world.resolution_m),
                int((xy[0] - world.origin_xy_m[0]) / world.resolution_m))

    seen = np.zeros(free.shape, dtype=bool)
    seen[cell(start_xy)] = free[cell(start_xy)]
    while True:
        grown = seen.copy()
        grown[1:, :] |= seen[:-1, :]
        grown[:-1, :] |= seen[1:, :]
        grown[:, 1:] |= seen[:, :-1]
        grown[:, :-1] |= seen[:, 1:]
        grown &= free
        if grown[cell(goal_xy)]:
            return True
        if np.array_equal(grown, seen):
            return False
        seen = grown


@pytest.mark.parametrize('route', list(ROUTES))
def test_start_and_goal_are_free_and_the_map_is_a_corridor(route):
    world = World(route, 0)
    x_m, y_m, yaw_rad = route_start_pose(world.route)
    assert not world.collides(x_m, y_m, ROBOT_RADIUS_M)
    assert not world.collides(*route_goal_xy(world.route), radius_m=ROBOT_RADIUS_M)
    # beside the first segment: free inside the corridor, wall beyond it
    normal = (-math.sin(yaw_rad), math.cos(yaw_rad))
    for across_m, wall in ((1.2, False), (2.0, True), (-2.0, True)):
        point = (x_m + 1.0 * math.cos(yaw_rad) + across_m * normal[0],
                 y_m + 1.0 * math.sin(yaw_rad) + across_m * normal[1])
        assert bool(world.truth_at(np.array([point[0]]), np.array([point[1]]))[0]) == wall


@pytest.mark.parametrize('route', EVALUATION_ROUTES)
@pytest.mark.parametrize('seed', [0, 3, 9, 17])
def test_every_world_leads_to_its_goal_on_the_map_and_in_truth(route, seed):
    world = World(route, seed)
    start, goal = route_start_pose(world.route)[:2], route_goal_xy(world.route)
    assert reachable(world.map_occupied, world, start, goal)
    assert reachable(world.truth_occupied, world, start, goal)


def test_a_blocking_obstacle_closes_the_corridor_and_leaves_its_detour():
    world = World('RS', 9)
    blocking = [o for o in world.course.unknown if o.kind == KIND_BLOCKING]
    assert blocking, 'RS seed 9 has blocking obstacles'
    obstacle = blocking[0]
    x_m, y_m, yaw_rad = world.route_pose_at(obstacle.route_arc_m)
    across = np.linspace(-world.corridor_half_width_m + 0.05, world.corridor_half_width_m - 0.05, 25)
    xs, ys = x_m - np.sin(yaw_rad) * across, y_m + np.cos(yaw_rad) * across
    assert np.all(world.truth_at(xs, ys)), 'the band spans the corridor'
    columns = ((xs - world.origin_xy_m[0]) / world.resolution_m).astype(int)
    rows = ((ys - world.origin_xy_m[1]) / world.resolution_m).astype(int)
    assert not np.any(world.map_occupied[rows, columns]), 'the map does not show it'
    start, goal = route_start_pose(world.route)[:2], route_goal_xy(world.route)
    assert reachable(world.truth_occupied, world, start, goal), 'its detour leads on'


def test_blocked_at_leaves_no_way_to_the_goal():
    world = World('RS', 0, blocked_at_m=10.0)
    start, goal = route_start_pose(world.route)[:2], route_goal_xy(world.route)
    assert reachable(world.map_occupied, world, start, goal)
    assert not reachable(world.truth_occupied, world, start, goal)


def test_known_obstacles_are_on_the_map_and_unknown_ones_only_in_truth():
    world = World('PT', 3)
    for obstacle in world.route.known_obstacles:
        assert world.truth_at(np.array([obstacle.x_m]), np.array([obstacle.y_m]))[0]
        column = int((obstacle.x_m - world.origin_xy_m[0]) / world.resolution_m)
        row = int((obstacle.y_m - world.origin_xy_m[1]) / world.resolution_m)
        assert world.map_occupied[row, column]
    local = [o for o in world.course.unknown if o.kind != KIND_BLOCKING]
    assert local
    for obstacle in local:
        column = int((obstacle.x_m - world.origin_xy_m[0]) / world.resolution_m)
        row = int((obstacle.y_m - world.origin_xy_m[1]) / world.resolution_m)
        assert world.truth_occupied[row, column] and not world.map_occupied[row, column]


def test_scan_sees_the_corridor_walls_and_nothing_beyond_range():
    world = World('profiling', 0)
    x_m, y_m, yaw_rad = 5.0, 0.0, 0.0          # the first straight runs along +x at y = 0
    angles = np.array([math.pi / 2.0, -math.pi / 2.0, 0.0])
    left, right, ahead = world.scan_ranges_m(x_m, y_m, yaw_rad, angles, 12.0)
    for wall_m in (left, right):
        assert abs(wall_m - world.corridor_half_width_m) <= world.resolution_m
    assert math.isinf(ahead), 'the straight is longer than the range'
    assert world.scan_ranges_m(x_m, y_m, yaw_rad, angles, 60.0)[2] == pytest.approx(55.0 + 1.5, abs=0.3)


def test_scan_agrees_with_the_circle_lidar_on_an_unknown_obstacle():
    from pecc_ros1.sim.lidar import scan_ranges_m
    world = World('PT', 3)
    obstacle = [o for o in world.course.unknown if o.kind != KIND_BLOCKING][0]
    x_m, y_m, yaw_rad = world.route_pose_at(obstacle.route_arc_m - 3.0)
    angles = np.array([0.0])
    grid_m = world.scan_ranges_m(x_m, y_m, yaw_rad, angles, 12.0)[0]
    exact_m = scan_ranges_m(x_m, y_m, yaw_rad, [(obstacle.x_m, obstacle.y_m, obstacle.radius_m)], angles, 12.0)[0]
    assert abs(grid_m - exact_m) <= 1.5 * world.resolution_m


def test_occupancy_values_are_row_major_from_the_origin(tmp_path):
    world = World('RS', 0)
    values = world.occupancy_values()
    assert len(values) == world.width_cells * world.height_cells
    assert set(values) <= {0, OCCUPIED}
    grid = np.asarray(values).reshape(world.height_cells, world.width_cells)
    assert np.array_equal(grid == OCCUPIED, world.map_occupied)
    pgm = world.write_map_server_files(str(tmp_path / 'rs.yaml'))
    with open(pgm, 'rb') as handle:
        header = handle.read(32)
    assert header.startswith(b'P5\n%d %d\n255\n' % (world.width_cells, world.height_cells))
    assert os.path.getsize(pgm) == len(b'P5\n%d %d\n255\n' % (world.width_cells, world.height_cells)) + len(values)
    text = (tmp_path / 'rs.yaml').read_text()
    assert 'image: rs.pgm' in text and ('origin: [%.6f, %.6f, 0.0]' % world.origin_xy_m) in text


def test_bad_geometry_is_refused():
    with pytest.raises(ValueError):
        World('RS', 0, corridor_half_width_m=0.0)
    with pytest.raises(ValueError):
        World('RS', 0, resolution_m=-0.1)
