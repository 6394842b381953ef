"""The simulated planning loop on its own: cycle timing, frequency rescaling, detection, the command."""
import math

import pytest

from pecc_ros1.sim import compute
from pecc_ros1.sim.course import get_course
from pecc_ros1.sim.params import DEFAULT_PARAMS
from pecc_ros1.sim.planning import Planner
from pecc_ros1.sim.routes import get_route, unknown_obstacles

PARAMS = DEFAULT_PARAMS
F_HZ = 1.5e9


def _course(route_name='PT', at_least=0):
    route = get_route(route_name)
    seed = next(seed for seed in range(100) if len(unknown_obstacles(route, seed)) >= at_least)
    return get_course(route, seed, PARAMS)


def test_a_cycle_publishes_one_jittered_latency_after_its_scan():
    planner = Planner(_course(), PARAMS)
    heard = []
    planner.add_listener(heard.append)
    planner.start_cycle(2.0, 0.0, 0.0, F_HZ, 1.0)
    nominal_s = compute.nominal_latency_s(F_HZ, 1.0)
    assert planner.scan_stamp_s == 2.0
    assert abs((planner.cmd_stamp_s - 2.0) / nominal_s - 1.0) <= 3.0 * PARAMS.latency_jitter_rel + 1e-12
    cmd_mps = planner.publish(planner.cmd_stamp_s)
    planner.announce(planner.cmd_stamp_s, F_HZ, 1.0)
    assert planner.latencies_s == [planner.last_latency_s] == [planner.cmd_stamp_s - 2.0]
    assert heard == planner.cycles and heard[0].index == 0 and heard[0].cmd_speed_mps == cmd_mps
    quiet = Planner(_course(), PARAMS, record_cycles=False)
    quiet.start_cycle(0.0, 0.0, 0.0, F_HZ, 1.0)
    quiet.publish(quiet.cmd_stamp_s)
    quiet.announce(quiet.cmd_stamp_s, F_HZ, 1.0)
    assert quiet.cycles == [] and len(quiet.latencies_s) == 1


def test_a_frequency_change_rescales_the_rest_of_the_cycle():
    planner = Planner(_course(), PARAMS)
    planner.start_cycle(0.0, 0.0, 0.0, F_HZ, 1.0)
    latency_s = planner.cmd_stamp_s
    planner.rescale(0.25 * latency_s, F_HZ, 2.0 * F_HZ)
    assert planner.cmd_stamp_s == pytest.approx(0.25 * latency_s + 0.75 * latency_s / 2.0)
    stamp_s = planner.cmd_stamp_s
    planner.rescale(stamp_s + 1.0, 2.0 * F_HZ, F_HZ)    # a cycle already due is not moved
    assert planner.cmd_stamp_s == stamp_s


def test_an_obstacle_is_detected_detection_range_before_its_detour():
    course = _course('PT', at_least=1)
    planner = Planner(course, PARAMS)
    seen_at_m = course.window_start_m[0] - PARAMS.detection_range_m
    planner.start_cycle(0.0, seen_at_m - 0.01, 1.0, F_HZ, 1.0)
    first_plan = planner.plan_xy_m
    assert planner.plan_version == 1 and not first_plan.flags.writeable
    planner.start_cycle(1.0, seen_at_m, 1.0, F_HZ, 1.0)
    assert planner.plan_version == 2 and planner.plan_xy_m is not first_plan
    assert len(planner.plan_xy_m) > 0 and planner.plan_xy_m is planner.plan_xy_m   # built once per plan


@pytest.mark.parametrize('s_max_mps', [0.05, 0.6, 2.4])
def test_the_command_respects_the_cap_the_floor_and_the_goal(s_max_mps):
    course = _course('RS')
    floor_mps = min(PARAMS.min_vel_trans_mps, s_max_mps)
    for travelled_m in (0.0, 0.3 * course.length_m, 0.7 * course.length_m):
        planner = Planner(course, PARAMS)
        planner.start_cycle(0.0, travelled_m, 0.5, F_HZ, s_max_mps)
        assert floor_mps <= planner.publish(1.0) <= s_max_mps
    near_goal = Planner(course, PARAMS)
    near_goal.start_cycle(0.0, course.length_m - 0.2, 0.0, F_HZ, s_max_mps)
    braking_mps = math.sqrt(2.0 * PARAMS.plan_decel_mps2 * 0.2)
    assert near_goal.publish(1.0) == pytest.approx(max(min(braking_mps, s_max_mps), floor_mps))
