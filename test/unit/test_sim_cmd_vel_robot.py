"""The simulated AGR under the real move_base: delayed commands, the drive, the bumper, the energy."""
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pecc_ros1.sim import compute
from pecc_ros1.sim.cmd_vel_robot import CmdVelRobot
from pecc_ros1.sim.cmd_vel_session import CmdVelSession
from pecc_ros1.sim.params import DEFAULT_PARAMS
from pecc_ros1.sim.session import route_start_pose
from pecc_ros1.sim.world import World

F_LOW_HZ = 1113.6e6
F_HIGH_HZ = 2265.6e6


def open_floor_robot(**kwargs):
    return CmdVelRobot((0.0, 0.0, 0.0), None, **kwargs)


def test_a_command_takes_effect_one_model_latency_after_it_arrives():
    robot = open_floor_robot(f_hz=F_LOW_HZ, s_max_mps=1.0)
    latency_s = compute.nominal_latency_s(F_LOW_HZ, 1.0, DEFAULT_PARAMS)
    assert robot.latency_s == pytest.approx(latency_s)
    assert robot.command(1.0, 0.0) == pytest.approx(latency_s)
    robot.advance(latency_s - 0.01)
    assert robot.speed_mps == 0.0
    robot.advance(0.02)
    assert 0.0 < robot.speed_mps < 0.1
    for _ in range(40):   # commands every 0.05 s keep the watchdog armed
        robot.command(1.0, 0.0)
        robot.advance(0.05)
    assert robot.speed_mps == pytest.approx(1.0)
    assert robot.y_m == pytest.approx(0.0) and robot.x_m > 1.0


def test_a_faster_cpu_reacts_sooner():
    slow, fast = open_floor_robot(f_hz=F_LOW_HZ, s_max_mps=2.0), open_floor_robot(f_hz=F_HIGH_HZ, s_max_mps=2.0)
    assert fast.latency_s < slow.latency_s
    slow.set_cpu_frequency(F_HIGH_HZ)
    assert slow.latency_s == pytest.approx(fast.latency_s)


def test_a_newer_command_never_overtakes_an_older_one():
    robot = open_floor_robot(f_hz=F_LOW_HZ, s_max_mps=2.4)
    first_s = robot.command(0.5, 0.0)
    robot.set_cpu_frequency(F_HIGH_HZ)
    robot.set_speed_cap(0.4)
    assert robot.command(0.2, 0.0) == pytest.approx(first_s)


def test_turning_in_place_follows_the_yaw_rate():
    robot = open_floor_robot(f_hz=F_HIGH_HZ, s_max_mps=0.4)
    latency_s = robot.latency_s
    for _ in range(40):
        robot.command(0.0, 0.5)
        robot.advance(0.05)
    assert robot.yaw_rad == pytest.approx(0.5 * (2.0 - latency_s), abs=1e-6)
    assert (robot.x_m, robot.y_m) == (0.0, 0.0)


def test_a_steady_arc_is_a_circle_of_speed_over_yaw_rate():
    robot = open_floor_robot(f_hz=F_HIGH_HZ, s_max_mps=1.0)
    radius_m = 2.0
    for _ in range(60):               # 3 s: up to 0.5 m/s and onto the arc
        robot.command(0.5, 0.5 / radius_m)
        robot.advance(0.05)
    assert robot.speed_mps == pytest.approx(0.5)
    x_m, y_m, yaw_rad = robot.pose
    centre = (x_m - radius_m * math.sin(yaw_rad), y_m + radius_m * math.cos(yaw_rad))
    for _ in range(60):
        robot.command(0.5, 0.5 / radius_m)
        robot.advance(0.05)
        assert math.hypot(robot.x_m - centre[0], robot.y_m - centre[1]) == pytest.approx(radius_m, abs=1e-3)


def test_backward_and_non_finite_commands():
    robot = open_floor_robot()
    robot.command(-1.0, 0.0)
    robot.advance(3.0)
    assert robot.x_m == 0.0
    with pytest.raises(ValueError):
        robot.command(math.nan, 0.0)
    with pytest.raises(ValueError):
        robot.command(0.0, math.inf)
    with pytest.raises(ValueError):
        robot.advance(-1.0)


def test_the_bumper_stops_the_robot_at_a_wall():
    world = World('RS', 0)
    robot = CmdVelRobot(route_start_pose(world.route), world, s_max_mps=1.0)
    for _ in range(400):              # the first corridor turns after 19 m: straight on into the wall
        robot.command(1.0, 0.0)
        robot.advance(0.1)
    assert robot.bumps > 0
    assert not world.collides(robot.x_m, robot.y_m, robot.footprint_radius_m)
    assert robot.odometer_m == pytest.approx(abs(robot.x_m - route_start_pose(world.route)[0]), abs=1e-6)


def test_a_standing_robot_draws_the_computing_rails_and_the_motors_standby():
    robot = open_floor_robot(f_hz=F_LOW_HZ, s_max_mps=0.8)
    robot.advance(10.0)
    _rails, static_w = compute.static_rails_w(F_LOW_HZ, 0.8, DEFAULT_PARAMS)
    assert robot.true_energy_j == pytest.approx(10.0 * (static_w + DEFAULT_PARAMS.motor_standby_w))
    assert sum(robot.true_rail_energy_j().values()) == pytest.approx(robot.true_energy_j)


@settings(max_examples=30)
@given(st.lists(st.tuples(st.floats(0.0, 2.4), st.floats(-1.0, 1.0), st.floats(0.0, 0.3)), min_size=1,
                max_size=30))
def test_energy_is_the_sum_of_the_rails_and_time_adds_up(steps):
    robot = open_floor_robot(f_hz=F_LOW_HZ, s_max_mps=1.2)
    total_s = 0.0
    for speed_mps, yaw_rate_radps, dt_s in steps:
        robot.command(speed_mps, yaw_rate_radps)
        robot.advance(dt_s)
        total_s += dt_s
    assert robot.time_s == pytest.approx(total_s)
    assert sum(robot.true_rail_energy_j().values()) == pytest.approx(robot.true_energy_j)
    assert robot.speed_mps >= 0.0
    assert robot.odometer_m >= math.hypot(robot.x_m, robot.y_m) - 1e-9


def test_a_session_task_is_the_truth_between_goal_and_result():
    session = CmdVelSession('RS', 0)
    session.advance(2.0)
    assert session.true_energy_j == 0.0
    assert session.start_task('g1') is None
    for _ in range(50):
        session.command(0.8, 0.0)
        session.advance(0.1)
    before_j = sum(session.true_rail_energy_j().values())
    summary = session.end_task('succeeded')
    assert summary['task_id'] == 'g1' and summary['outcome'] == 'succeeded'
    assert summary['duration_s'] == pytest.approx(5.0)
    assert summary['distance_m'] == pytest.approx(session.robot.odometer_m)
    assert summary['true_energy_j'] == pytest.approx(sum(summary['rail_energy_j'].values()))
    assert 0.0 < summary['true_energy_j'] < before_j
    assert session.end_task('aborted') is None


def test_a_new_goal_preempts_the_task_in_progress():
    session = CmdVelSession('RS', 0)
    session.start_task('g1')
    session.advance(1.0)
    replaced = session.start_task('g2')
    assert replaced['task_id'] == 'g1' and replaced['outcome'] == 'preempted'
    assert session.task_id == 'g2'


def test_reset_puts_the_robot_at_the_start_in_the_seeds_world():
    session = CmdVelSession('RS', 0)
    for _ in range(30):
        session.command(1.0, 0.2)
        session.advance(0.1)
    assert session.pose != route_start_pose(session.world.route)
    session.reset(9)
    assert session.seed == 9 and session.world.seed == 9 and session.robot.world is session.world
    assert session.pose == route_start_pose(session.world.route)
    session.advance(2.0)
    assert session.speed_mps == 0.0 and session.pose == route_start_pose(session.world.route)


def test_rail_readings_average_the_truth():
    session = CmdVelSession('RS', 0)
    readings = []
    for _ in range(200):
        session.command(1.0, 0.0)
        session.advance(0.02)
        readings.append(sum(session.read_rails().values()) * 0.02)
    assert sum(readings) == pytest.approx(sum(session.true_rail_energy_j().values()), rel=0.01)
