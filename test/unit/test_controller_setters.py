"""The TaskController setters pecc_node's dynamic_reconfigure callback uses (budget, stale_after_s), and
mark_applied(None) after a restore."""
import math

import pytest

from pecc_ros1.controller import TaskController
from pecc_ros1.policy import Settings


def make(xavier_profile):
    return TaskController(xavier_profile, Settings(mode='fixed', fixed_f_hz=2.2656e9, fixed_s_max_mps=1.0),
                          ['cpu'], default_budget_j=3000.0, stale_after_s=1.0)


def test_the_default_budget_applies_from_the_next_task(xavier_profile):
    controller = make(xavier_profile)
    controller.start_task('a', 0.0)
    controller.set_default_budget(1200.0)
    assert controller.task.budget_j == 3000.0, 'the task in progress keeps its budget'
    controller.end_task(1.0, 'succeeded')
    controller.start_task('b', 2.0)
    assert controller.task.budget_j == 1200.0


def test_stale_after_changes_when_a_silent_rail_is_stale(xavier_profile):
    controller = make(xavier_profile)
    controller.on_rail_sample('cpu', 0.0, 10.0)
    controller.tick(0.5)
    assert not controller.status(0.5)['sensor_stale']
    controller.set_stale_after(0.2)
    controller.tick(0.5)
    assert controller.status(0.5)['sensor_stale']


@pytest.mark.parametrize('setter, value', [('set_default_budget', -1.0), ('set_default_budget', math.nan),
                                           ('set_stale_after', 0.0), ('set_stale_after', math.inf)])
def test_setters_refuse_values_that_are_not_a_budget_or_a_period(xavier_profile, setter, value):
    controller = make(xavier_profile)
    with pytest.raises(ValueError):
        getattr(controller, setter)(value)
    assert (controller.default_budget_j, controller.meter.stale_after_s) == (3000.0, 1.0)


def test_mark_applied_none_means_no_pair_in_force(xavier_profile):
    controller = make(xavier_profile)
    controller.on_plan([(0.0, 0.0), (10.0, 0.0)])
    controller.on_pose(0.0, 0.0)
    controller.start_task('a', 0.0)
    decision = controller.tick(0.1)
    controller.mark_applied(decision)
    assert controller.status(0.1)['s_max_mps'] == 1.0
    controller.mark_applied(None)
    assert math.isnan(controller.status(0.2)['s_max_mps'])


def test_a_lost_pose_holds_the_pair_until_a_pose_comes(xavier_profile):
    """pecc_node calls on_pose_lost when its pose is too old: pecc_delta must not decide on the d_r of
    the last pose (the robot may be anywhere by now), and decides again once a pose comes."""
    controller = TaskController(xavier_profile, Settings(mode='pecc_delta', delta_s=0.5), ['cpu'],
                                default_budget_j=300.0)
    controller.on_plan([(float(x), 0.0) for x in range(11)])
    controller.on_pose(0.0, 0.0)
    controller.start_task('a', 0.0)
    first = controller.tick(0.1)
    assert first is not None
    controller.mark_applied(first)
    controller.on_pose_lost()
    assert controller.last_pose is None and math.isnan(controller.status(0.2)['remaining_distance_m'])
    # A much larger budget restarts the policy: with a d_r to go on it would decide at once.
    assert controller.set_budget(3000.0, 0.2)
    assert [controller.tick(t) for t in (0.3, 0.9, 1.5)] == [None, None, None]
    assert controller.status(1.5)['s_max_mps'] == first.s_max_mps
    controller.on_pose(1.0, 0.0)
    resumed = controller.tick(1.6)
    assert resumed is not None and not resumed.same_pair(first)
    assert controller.remaining_distance_m == pytest.approx(9.0)
