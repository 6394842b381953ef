"""SimSession (the state behind sim_agr), Pacer, the lidar: goals, teleports, energy across tasks, stamps."""
import math

import numpy as np
import pytest

from pecc_ros1.sim import compute
from pecc_ros1.sim.lidar import beam_angles_rad, scan_ranges_m
from pecc_ros1.sim.pacing import Pacer
from pecc_ros1.sim.physics import AgrSim
from pecc_ros1.sim.routes import get_route, unknown_obstacles
from pecc_ros1.sim.session import (GOAL_ALREADY_THERE, GOAL_REJECTED, GOAL_ROUTE, GOAL_ROUTE_START, GOAL_STRAIGHT,
                                   MIN_CAP_MPS, OUTCOME_PREEMPTED, OUTCOME_SUCCEEDED, SimSession, idle_rail_power_w,
                                   plan_goal, route_goal_xy, route_start_pose)

F_HZ = 1.8e9


def _drive(session, step_s=0.02, limit_s=2000.0):
    """Advance until the task ends; (summary, cycles)."""
    cycles = []
    while session.time_s < limit_s:
        events = session.advance(step_s)
        cycles.extend(events.cycles)
        if events.finished is not None:
            return events.finished, cycles
    raise AssertionError('task did not end within %.0f s' % limit_s)


# ------------------------------------------------------------------------------------------ goals
def test_a_route_goal_drives_that_route_and_its_start_resets_there():
    rs, pt = get_route('RS'), get_route('PT')
    assert plan_goal(route_goal_xy(pt), (0.0, 0.0), rs).route is pt
    assert plan_goal(route_goal_xy(pt), (0.0, 0.0), rs).kind == GOAL_ROUTE
    start = route_start_pose(pt)[:2]
    assert plan_goal((start[0] + 0.3, start[1]), (0.0, 0.0), rs).kind == GOAL_ROUTE_START


def test_other_goals_follow_the_unmatched_policy():
    rs = get_route('RS')
    here = (100.0, 100.0)
    assert plan_goal((100.2, 100.1), here, rs).kind == GOAL_ALREADY_THERE
    leg = plan_goal((110.0, 100.0), here, rs, unmatched_goal='straight')
    assert leg.kind == GOAL_STRAIGHT and leg.route.length_m == pytest.approx(10.0)
    assert plan_goal((110.0, 100.0), here, rs, unmatched_goal='route').route is rs
    assert plan_goal((110.0, 100.0), here, rs, unmatched_goal='reject').kind == GOAL_REJECTED
    assert plan_goal((math.nan, 0.0), here, rs).kind == GOAL_REJECTED
    with pytest.raises(ValueError):
        SimSession('RS', unmatched_goal='fly')


def test_a_route_task_is_the_in_process_run_shifted_in_time():
    seed = next(s for s in range(50) if len(unknown_obstacles('RS', s)) >= 2)
    session = SimSession('PT', seed=seed, f_hz=F_HZ, s_max_mps=1.2)
    session.advance(3.0)  # idle first: the task starts at 3 s of session time
    assert session.start_task('g1', session.plan_goal(*route_goal_xy(get_route('RS')))) is None
    assert session.task_teleported  # the robot stood at PT's start
    summary, cycles = _drive(session)
    reference = AgrSim('RS', seed, f_hz=F_HZ, s_max_mps=1.2)
    reference.run()
    assert summary['outcome'] == OUTCOME_SUCCEEDED and summary['route'] == 'RS' and summary['teleported']
    assert summary['true_energy_j'] == pytest.approx(reference.true_energy_j, rel=1e-9)
    assert summary['duration_s'] == pytest.approx(reference.time_s, rel=1e-9)
    assert summary['start_stamp_s'] == pytest.approx(3.0)
    assert summary['plan_version'] == 1 + len(unknown_obstacles('RS', seed))
    assert cycles[0].scan_stamp_s == pytest.approx(3.0)
    assert all(cycle.cmd_stamp_s - cycle.scan_stamp_s == pytest.approx(cycle.latency_s) for cycle in cycles)
    assert not session.active and session.pose[:2] == pytest.approx(route_goal_xy(get_route('RS')), abs=0.2)


def test_ending_a_step_at_each_command_keeps_the_run_identical():
    plain, cut = SimSession('RS', seed=1, f_hz=F_HZ, s_max_mps=1.0), SimSession('RS', seed=1, f_hz=F_HZ, s_max_mps=1.0)
    goal = route_goal_xy(get_route('RS'))
    for session in (plain, cut):
        session.start_task('g', session.plan_goal(*goal))
    plain_summary, _ = _drive(plain)
    cut_cycles = []
    while True:
        next_cmd = cut.next_cmd_stamp_s
        step = 0.02 if not cut.time_s < next_cmd < cut.time_s + 0.02 else next_cmd - cut.time_s
        events = cut.advance(step)
        for cycle in events.cycles:
            assert cycle.cmd_stamp_s == pytest.approx(cut.time_s, abs=1e-9)  # the step ended at the command
        cut_cycles.extend(events.cycles)
        if events.finished is not None:
            break
    assert events.finished['true_energy_j'] == pytest.approx(plain_summary['true_energy_j'], rel=1e-9)
    assert len(cut_cycles) > 50


def test_the_seed_increment_gives_each_driven_task_its_own_obstacles():
    session = SimSession('RS', seed=4, seed_increment=10, s_max_mps=2.0)
    goal = route_goal_xy(get_route('RS'))
    seeds = []
    for task in range(2):
        session.start_task('g%d' % task, session.plan_goal(*goal))
        seeds.append(_drive(session)[0]['seed'])
    assert seeds == [4, 14]


def test_cancel_stops_the_robot_where_it_is_and_reports_preempted():
    session = SimSession('RS', seed=0, s_max_mps=1.0)
    session.start_task('g', session.plan_goal(*route_goal_xy(get_route('RS'))))
    session.advance(10.0)
    x_m, y_m, _ = session.pose
    summary = session.cancel_task()
    assert summary['outcome'] == OUTCOME_PREEMPTED and summary['duration_s'] == pytest.approx(10.0)
    assert 3.0 < summary['distance_m'] < 11.0
    assert session.pose[:2] == (x_m, y_m) and session.speed_mps == 0.0 and session.next_cmd_stamp_s == math.inf
    assert session.start_task('h', session.plan_goal(x_m + 0.1, y_m))['kind'] == GOAL_ALREADY_THERE


def test_a_straight_leg_ends_at_the_goal():
    session = SimSession('RS', s_max_mps=1.5, unmatched_goal='straight')
    x0, y0, _ = session.pose
    session.start_task('leg', session.plan_goal(x0, y0 + 8.0))
    summary, _ = _drive(session)
    assert summary['kind'] == GOAL_STRAIGHT and summary['outcome'] == OUTCOME_SUCCEEDED
    assert session.pose[:2] == pytest.approx((x0, y0 + 8.0), abs=0.15)
    assert summary['distance_m'] == pytest.approx(8.0, abs=0.15)


# ------------------------------------------------------------------------------------------ controls
def test_speed_cap_and_frequency_reach_the_task_in_progress():
    session = SimSession('RS', s_max_mps=0.5, f_hz=2.2656e9)
    session.start_task('g', session.plan_goal(*route_goal_xy(get_route('RS'))))
    session.advance(8.0)
    assert session.speed_mps <= 0.5 + 1e-9
    session.set_speed_cap(1.4)
    session.set_cpu_frequency(1.1136e9)
    session.advance(8.0)
    assert session.sim.s_max_mps == 1.4 and session.sim.f_hz == 1.1136e9
    assert session.speed_mps > 0.5
    session.set_speed_cap(0.0)
    assert session.s_max_mps == MIN_CAP_MPS


# ------------------------------------------------------------------------------------------ energy
def test_rails_integrate_idle_time_and_tasks_and_read_as_noisy_means():
    session = SimSession('RS', seed=2, f_hz=F_HZ, s_max_mps=1.0)
    idle_w = idle_rail_power_w(F_HZ, 1.0)
    session.advance(2.0)
    first = session.read_rails()
    assert set(first) == set(compute.RAILS)
    for rail in compute.RAILS:
        assert first[rail] == pytest.approx(idle_w[rail], rel=0.1, abs=0.1)
    session.start_task('g', session.plan_goal(*route_goal_xy(get_route('RS'))))
    summary, _ = _drive(session, step_s=0.5)
    tail_s = session.time_s - summary['end_stamp_s']   # the finishing step's rest is idle
    session.advance(1.0)
    idle_total_w = sum(idle_w.values())
    expected_j = summary['true_energy_j'] + idle_total_w * (2.0 + tail_s + 1.0)
    assert sum(session.true_rail_energy_j().values()) == pytest.approx(expected_j, rel=1e-9)


def test_read_rails_averages_over_the_time_since_the_last_read():
    session = SimSession('RS', seed=2, f_hz=F_HZ, s_max_mps=1.2)
    session.start_task('g', session.plan_goal(*route_goal_xy(get_route('RS'))))
    total_j = 0.0
    for _ in range(500):
        session.advance(0.02)
        total_j += sum(session.read_rails().values()) * 0.02
    assert total_j == pytest.approx(sum(session.true_rail_energy_j().values()), rel=0.01)


# ------------------------------------------------------------------------------------------ pacing, lidar
def test_pacer_sleeps_to_the_speedup_and_rebases_when_far_behind():
    wall = [100.0]
    slept = []

    def sleep(seconds):
        slept.append(seconds)
        wall[0] += seconds

    pacer = Pacer(4.0, max_lag_s=0.25, clock=lambda: wall[0], sleep=sleep)
    pacer.start(0.0)
    pacer.wait_until(2.0)
    assert slept == [pytest.approx(0.5)]
    wall[0] += 1.0                       # the caller stalled for a second of wall time
    pacer.wait_until(2.1)                # 0.975 s late: re-based, no sleep
    assert pacer.lag_events == 1 and len(slept) == 1
    pacer.wait_until(2.5)
    assert slept[-1] == pytest.approx(0.1)
    with pytest.raises(ValueError):
        Pacer(0.0)


def test_pacer_due_time_follows_the_schedule_and_its_rebase():
    wall = [100.0]
    pacer = Pacer(2.0, max_lag_s=0.25, clock=lambda: wall[0], sleep=lambda seconds: None)
    assert pacer.due_s(5.0) == 100.0     # not started: now
    pacer.start(1.0)
    assert pacer.due_s(3.0) == pytest.approx(101.0)
    wall[0] = 110.0                      # far behind: the next wait re-bases on now
    pacer.wait_until(3.0)
    assert pacer.due_s(3.0) == pytest.approx(110.0) and pacer.due_s(4.0) == pytest.approx(110.5)


def test_lidar_sees_the_nearest_surface_and_nothing_beyond_its_range():
    angles = beam_angles_rad(4)                     # -pi, -pi/2, 0, pi/2
    ranges = scan_ranges_m(0.0, 0.0, 0.0, [(5.0, 0.0, 1.0), (8.0, 0.0, 1.0), (0.0, -3.0, 0.5)], angles, 25.0)
    assert ranges[2] == pytest.approx(4.0)          # ahead: the nearer circle's surface
    assert ranges[1] == pytest.approx(2.5)          # right (-pi/2)
    assert np.isinf(ranges[0]) and np.isinf(ranges[3])
    turned = scan_ranges_m(0.0, 0.0, math.pi / 2, [(0.0, 5.0, 1.0)], angles, 25.0)
    assert turned[2] == pytest.approx(4.0)          # the beams turn with the robot
    assert np.isinf(scan_ranges_m(0.0, 0.0, 0.0, [(50.0, 0.0, 1.0)], angles, 25.0)).all()
