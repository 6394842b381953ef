"""~status's budget_insufficient is the forecast's word (forecast EBU > 1), not the decision's reserve:
a decision that needed epsilon > 0 beyond its planning budget per metre (pecc_cal's holds a detour
reserve) is reserve_needed, and budget_insufficient stays False while the forecast holds (issue 11, item 9)."""
import copy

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
    controller = TaskController(xavier_profile, Settings(mode='pecc0'), ['cpu'], default_budget_j=1.0)
    controller.start_task('t', 0.0)
    status = controller.status(0.1)
    assert status['forecast_ebu'] != status['forecast_ebu']  # NaN: no plan, no pose
    assert not status['budget_insufficient'] and not status['reserve_needed']
