"""TaskController on a synthetic drive: a straight 100 m plan, the robot at a constant speed."""
import json

import pytest

from pecc_ros1.controller import TaskController
from pecc_ros1.ledger import read_ledger
from pecc_ros1.policy import Settings

RAILS = ['cpu', 'motors']
PLAN = [(float(x), 0.0) for x in range(0, 101)]


def drive(controller, start_s, end_s, speed_mps=1.0, cpu_w=10.0, motors_w=20.0, dt_s=0.1, rails=RAILS,
          start_x_m=0.0):
    """Feed rails, pose and ticks; returns the decisions made."""
    decisions = []
    t = start_s
    while t <= end_s + 1e-9:
        if 'cpu' in rails:
            controller.on_rail_sample('cpu', t, cpu_w)
        if 'motors' in rails:
            controller.on_rail_sample('motors', t, motors_w)
        controller.on_pose(start_x_m + speed_mps * (t - start_s), 0.0)
        decision = controller.tick(t)
        if decision is not None:
            controller.mark_applied(decision)
            decisions.append((round(t, 3), decision))
        t += dt_s
    return decisions


def make(xavier_profile, tmp_path, **settings):
    return TaskController(xavier_profile, Settings(**settings), RAILS, default_budget_j=3000.0,
                          stale_after_s=0.5, ledger_path=str(tmp_path / 'ledger.jsonl'))


def test_pecc0_task_from_start_to_ledger(xavier_profile, tmp_path):
    controller = make(xavier_profile, tmp_path, mode='pecc0', rd_des_m=0.8)
    controller.on_plan(PLAN)
    controller.start_task('goal-1', 0.0, budget_j=2500.0)
    decisions = drive(controller, 0.0, 10.0)
    assert len(decisions) == 1 and decisions[0][0] == 0.0
    assert decisions[0][1].budget_j_per_m == pytest.approx(25.0)
    assert controller.energy_consumed_j() == pytest.approx(300.0, rel=1e-6)
    status = controller.status(10.0)
    assert status['task_id'] == 'goal-1' and status['task_active']
    assert status['remaining_distance_m'] == pytest.approx(90.0, abs=0.2)
    assert status['energy_available_j'] == pytest.approx(2200.0, rel=1e-4)
    assert status['power_w'] == pytest.approx(30.0)
    record = controller.end_task(10.0, 'succeeded')
    assert record['outcome'] == 'succeeded'
    assert record['ebu'] == pytest.approx(300.0 / 2500.0, rel=1e-6)
    assert record['distance_m'] == pytest.approx(10.0, abs=0.11)
    assert record['initial_plan_length_m'] == pytest.approx(100.0)
    lines = read_ledger(str(tmp_path / 'ledger.jsonl'))
    assert len(lines) == 1 and lines[0]['task_id'] == 'goal-1'
    assert lines[0]['decisions'][0]['f_hz'] == decisions[0][1].f_hz
    assert not controller.task_active


def test_pecc_delta_redecides_and_logs_each_decision(xavier_profile, tmp_path):
    controller = make(xavier_profile, tmp_path, mode='pecc_delta', rd_des_m=0.8, delta_s=5.0)
    controller.on_plan(PLAN)
    controller.start_task('g', 0.0, budget_j=3000.0)
    # Far more power than the profile predicts: later decisions must pick cheaper pairs.
    decisions = drive(controller, 0.0, 30.0, cpu_w=60.0, motors_w=60.0)
    assert decisions[0][0] == 0.0
    assert len(decisions) >= 2
    assert decisions[-1][1].j_per_m < decisions[0][1].j_per_m
    record = controller.end_task(30.0, 'aborted')
    assert len(record['decisions']) == len(decisions)
    assert all(entry['redecision'] for entry in record['decisions'][1:])


def test_budget_before_goal_applies_to_the_next_task_and_during_redecides(xavier_profile, tmp_path):
    controller = make(xavier_profile, tmp_path, mode='pecc0', rd_des_m=0.8)
    assert controller.set_budget(2000.0, 0.0)
    assert not controller.set_budget(float('nan'), 0.0)
    assert not controller.set_budget(-1.0, 0.0)
    controller.on_plan(PLAN)
    controller.start_task('g', 0.0)
    first = drive(controller, 0.0, 1.0)
    assert first[0][1].budget_j_per_m == pytest.approx(20.0)
    controller.set_budget(4000.0, 1.0)
    later = drive(controller, 1.1, 2.0, start_x_m=1.1)
    assert len(later) == 1 and later[0][1].budget_j_per_m > 35.0
    controller.end_task(2.0, 'succeeded')
    controller.start_task('next', 3.0)
    assert controller.task.budget_j == 3000.0  # back to the default


def test_no_plan_holds_and_empty_plan_is_ignored(xavier_profile, tmp_path):
    controller = make(xavier_profile, tmp_path, mode='pecc0')
    controller.start_task('g', 0.0)
    assert drive(controller, 0.0, 1.0) == []
    assert not controller.on_plan([])
    assert drive(controller, 1.1, 2.0) == []
    controller.on_plan(PLAN)
    assert len(drive(controller, 2.1, 2.5)) == 1


def test_stale_rail_is_estimated_from_the_applied_pair(xavier_profile, tmp_path):
    controller = make(xavier_profile, tmp_path, mode='fixed', fixed_f_hz=2.2656e9, fixed_s_max_mps=1.0)
    controller.on_plan(PLAN)
    controller.start_task('g', 0.0)
    drive(controller, 0.0, 2.0)
    before = controller.energy_consumed_j()
    drive(controller, 2.1, 6.0, rails=['cpu'], start_x_m=2.1)
    status = controller.status(6.0)
    assert status['sensor_stale']
    predicted_w = controller.applied.power_w
    # motors' share (20 of 30 W) of the predicted total while it was silent.
    estimated = controller.meter.estimated_energy_j
    assert estimated == pytest.approx(predicted_w * 2.0 / 3.0 * (6.0 - 2.0 - 0.0), rel=0.05)
    assert controller.energy_consumed_j() > before
    drive(controller, 6.1, 7.0, start_x_m=6.1)
    assert not controller.status(7.0)['sensor_stale']
    record = controller.end_task(7.0, 'succeeded')
    assert record['estimated_energy_j'] == pytest.approx(estimated)


def test_mode_change_mid_task_starts_the_new_mode(xavier_profile, tmp_path):
    controller = make(xavier_profile, tmp_path, mode='off')
    controller.on_plan(PLAN)
    controller.start_task('g', 0.0)
    assert drive(controller, 0.0, 1.0) == []
    controller.update_settings(Settings(mode='ee', rd_des_m=0.5), 1.0)
    decisions = drive(controller, 1.1, 2.0, start_x_m=1.1)
    assert len(decisions) == 1 and decisions[0][1].policy == 'ee'
    controller.update_settings(Settings(mode='ee', rd_des_m=0.9), 2.0)  # same mode: no new decision
    assert drive(controller, 2.1, 3.0, start_x_m=2.1) == []


def test_forecast_uses_the_measured_ratio(xavier_profile, tmp_path):
    controller = make(xavier_profile, tmp_path, mode='fixed', fixed_f_hz=2.2656e9, fixed_s_max_mps=1.0)
    controller.on_plan(PLAN)
    controller.start_task('g', 0.0, budget_j=3000.0)
    drive(controller, 0.0, 20.0, cpu_w=15.0, motors_w=15.0)
    status = controller.status(20.0)
    # 30 W at 1 m/s = 30 J/m measured; the forecast is consumed + 30 J/m x 80 m.
    assert status['predicted_j_per_m'] == pytest.approx(30.0, rel=0.02)
    assert status['predicted_energy_at_arrival_j'] == pytest.approx(600.0 + 30.0 * 80.0, rel=0.02)
    assert status['forecast_ebu'] == pytest.approx(3000.0 / 3000.0, rel=0.02)


def test_a_new_goal_preempts_the_old_task(xavier_profile, tmp_path):
    controller = make(xavier_profile, tmp_path, mode='off')
    controller.start_task('a', 0.0)
    controller.start_task('b', 5.0)
    lines = read_ledger(str(tmp_path / 'ledger.jsonl'))
    assert [line['task_id'] for line in lines] == ['a'] and lines[0]['outcome'] == 'preempted'
    assert controller.end_task(6.0, 'cancelled')['task_id'] == 'b'
    assert controller.end_task(7.0, 'succeeded') is None


def test_status_between_tasks_is_json_safe(xavier_profile, tmp_path):
    from pecc_ros1.ledger import json_safe
    controller = make(xavier_profile, tmp_path)
    status = controller.status(0.0)
    assert not status['task_active'] and status['task_id'] == ''
    json.dumps(json_safe(status), allow_nan=False)


def test_pecc_cal_carries_the_measured_power_ratio_to_the_next_task(xavier_profile, tmp_path):
    # The ratio is the robot's, not the route's: the next task's first decision starts from it.
    controller = make(xavier_profile, tmp_path, mode='pecc_cal', rd_des_m=0.8)
    assert controller.power_ratio_prior == 1.0 and controller.power_ratios_measured == 0
    controller.on_plan(PLAN)
    controller.start_task('g1', 0.0, budget_j=5000.0)
    assert controller.task.power_ratio_prior == 1.0 and controller.power_ratio_so_far() == (1.0, 0.0)
    drive(controller, 0.0, 30.0, cpu_w=30.0, motors_w=30.0)
    measured = controller.policy.model.measured_power_ratio()
    assert measured is not None and abs(measured - 1.0) > 0.05
    ratio_so_far, learnt_s = controller.power_ratio_so_far()
    assert ratio_so_far == pytest.approx(measured, rel=0.01) and 20.0 < learnt_s <= 30.0
    controller.end_task(30.0, 'succeeded')
    assert controller.power_ratio_prior == pytest.approx(measured) and controller.power_ratios_measured == 1
    controller.on_plan(PLAN)
    controller.start_task('g2', 31.0, budget_j=5000.0)
    assert controller.policy.ratio == pytest.approx(measured)  # before anything is measured
    assert controller.task.power_ratio_prior == pytest.approx(measured)
    # A task too short to measure the robot (and a mode that does not learn) keep the carried ratio.
    drive(controller, 31.0, 33.0, cpu_w=60.0, motors_w=60.0)
    controller.end_task(33.0, 'aborted')
    assert controller.power_ratio_prior == pytest.approx(measured) and controller.power_ratios_measured == 1
    controller.update_settings(Settings(mode='pecc0', rd_des_m=0.8), 34.0)
    controller.on_plan(PLAN)
    controller.start_task('g3', 34.0, budget_j=5000.0)
    assert controller.power_ratio_so_far() is None  # pecc0 measures nothing
    drive(controller, 34.0, 60.0)
    controller.end_task(60.0, 'succeeded')
    assert controller.power_ratio_prior == pytest.approx(measured) and controller.power_ratios_measured == 1
