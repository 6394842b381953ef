"""~status's budget_insufficient is the forecast's word (forecast EBU > 1), not the decision's reserve:
a decision that needed epsilon > 0 beyond its planning budget per metre (pecc_cal's holds a detour
reserve) is reserve_needed, and budget_insufficient stays False while the forecast holds (issue 11, item 9).
A budget below what the first metre costs at the most efficient pair is insufficient whatever the forecast
(none yet, or an infinite EBU), and one above max_budget_j is refused (issue 22)."""
import copy
import sys

import pytest

from pecc_ros1.controller import TaskController
from pecc_ros1.policy import Settings

PLAN = [(float(x), 0.0) for x in range(0, 101)]


def started(profile, budget_j):
    controller = TaskController(profile, Settings(mode='pecc0', rd_des_m=0.8), ['cpu'], default_budget_j=budget_j)
    controller.on_plan(PLAN)
    controller.start_task('t', 0.0)
    controller.on_rail_sample('cpu', 0.0, 10.0)
    controller.on_pose(0.0, 0.0)
    decision = controller.tick(0.1)
    assert decision is not None
    controller.mark_applied(decision)
    return controller, decision


def test_a_decision_with_reserve_under_a_forecast_that_holds_is_not_insufficient(xavier_profile):
    controller, decision = started(xavier_profile, 1e6)
    status = controller.status(0.2)
    assert status['forecast_ebu'] < 1.0 and not status['budget_insufficient'] and not status['reserve_needed']
    # pecc_cal's decision against its planning E_bpm (detour reserve included) needed epsilon > 0:
    reserved = copy.copy(decision)
    reserved.epsilon_j_per_m = 0.5
    controller.policy.current = reserved
    status = controller.status(0.2)
    assert status['reserve_needed'] and status['epsilon_j_per_m'] == 0.5
    assert status['forecast_ebu'] < 1.0 and not status['budget_insufficient'], 'the forecast holds'


def test_a_forecast_above_the_budget_is_insufficient(xavier_profile):
    controller, decision = started(xavier_profile, 1.0)  # 1 J for 100 m: no pair can hold it
    status = controller.status(0.2)
    assert status['forecast_ebu'] > 1.0 and status['budget_insufficient'] and status['reserve_needed']


def test_no_forecast_no_flag(xavier_profile):
    controller = TaskController(xavier_profile, Settings(mode='pecc0'), ['cpu'], default_budget_j=1000.0)
    controller.start_task('t', 0.0)
    status = controller.status(0.1)
    assert status['forecast_ebu'] != status['forecast_ebu']  # NaN: no plan, no pose
    assert not status['budget_insufficient'] and not status['reserve_needed']


@pytest.mark.parametrize('budget_j', [5e-324, 1e-9, 0.0])
def test_a_budget_below_the_first_metre_is_insufficient_forecast_or_not(xavier_profile, budget_j):
    least_j_per_m = float(xavier_profile.pair_j_per_m.min())
    controller = TaskController(xavier_profile, Settings(mode='pecc0'), ['cpu'], default_budget_j=budget_j)
    controller.start_task('t', 0.0)
    assert controller.first_metre_j() == pytest.approx(least_j_per_m)
    status = controller.status(0.1)
    assert status['budget_insufficient'], 'no forecast yet: the first metre says it'
    reason = controller.budget_shortfall(status['forecast_ebu'])
    assert 'below the %.4g J the first metre costs at the most efficient pair' % least_j_per_m in reason
    controller, _ = started(xavier_profile, budget_j)
    status = controller.status(0.2)
    assert status['budget_insufficient'], 'a forecast EBU of %r is insufficient too' % status['forecast_ebu']


def test_the_first_metre_of_a_shorter_task_is_its_plan(xavier_profile):
    least_j_per_m = float(xavier_profile.pair_j_per_m.min())
    controller = TaskController(xavier_profile, Settings(mode='pecc0'), ['cpu'], default_budget_j=0.6 * least_j_per_m)
    controller.on_plan([(0.0, 0.0), (0.5, 0.0)])
    controller.start_task('t', 0.0)
    assert controller.first_metre_j() == pytest.approx(0.5 * least_j_per_m)
    assert controller.budget_too_small(0.6 * least_j_per_m) is None
    assert controller.budget_too_small(0.4 * least_j_per_m) is not None


@pytest.mark.parametrize('budget_j', [1e308, sys.float_info.max, 1e8 * (1 + 1e-15)])
def test_a_budget_above_max_budget_j_is_refused(xavier_profile, budget_j):
    controller = TaskController(xavier_profile, Settings(mode='pecc0'), ['cpu'])
    assert 'max_budget_j 1e+08 J' in controller.budget_refusal(budget_j)
    assert not controller.set_budget(budget_j, 0.0) and controller.pending_budget_j is None
    with pytest.raises(ValueError, match='max_budget_j'):
        controller.set_default_budget(budget_j)
    assert controller.set_budget(1e8, 0.0), 'the bound itself is taken'
    bounded = TaskController(xavier_profile, Settings(mode='pecc0'), ['cpu'], max_budget_j=5000.0)
    assert bounded.budget_refusal(5000.0) is None and bounded.budget_refusal(5000.5) is not None
