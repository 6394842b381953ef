"""Regenerative braking in the ledger (issue 15 item 7): the INA260's MOTORS_REGEN rail is its own figure,
regen_energy_j per task, never subtracted from or added to the consumed energy_j."""
import pytest

from pecc_ros1.controller import TaskController
from pecc_ros1.ledger import read_ledger
from pecc_ros1.policy import Settings

PLAN = [(float(x), 0.0) for x in range(0, 101)]


def make(profile, path, rails):
    controller = TaskController(profile, Settings(mode='fixed', fixed_f_hz=1.4208e9, fixed_s_max_mps=1.0), rails,
                                stale_after_s=0.5, ledger_path=path)
    controller.on_plan(PLAN)
    return controller


def drive(controller, start_s, end_s, regen_w, dt_s=0.1):
    """cpu 10 W and motors 20 W drawn; regen_w(t) [W] flowing back on MOTORS_REGEN (None: not published)."""
    steps = int(round((end_s - start_s) / dt_s))
    for k in range(steps + 1):
        t = start_s + k * dt_s
        controller.on_rail_sample('cpu', t, 10.0, received_s=t)
        controller.on_rail_sample('motors', t, 20.0, received_s=t)
        if regen_w is not None and regen_w(t) is not None:
            controller.on_rail_sample('MOTORS_REGEN', t, regen_w(t), received_s=t)
        controller.on_pose(t - start_s, 0.0)
        controller.tick(t)


def braking(t):
    return 6.0 if 4.0 <= t % 10.0 <= 6.0 else 0.0   # 6 W back for 2 s of each 10 s task


def test_regeneration_is_its_own_figure_per_task(xavier_profile, tmp_path):
    path = str(tmp_path / 'ledger.jsonl')
    controller = make(xavier_profile, path, ['cpu', 'motors', 'MOTORS_REGEN'])
    plain = make(xavier_profile, str(tmp_path / 'plain.jsonl'), ['cpu', 'motors'])
    for run, regen in ((controller, braking), (plain, None)):
        run.start_task('t1', 0.0, budget_j=2000.0)
        drive(run, 0.0, 10.0, regen)
        run.end_task(10.0, 'succeeded')
        run.start_task('t2', 10.0, budget_j=2000.0)
        drive(run, 10.0, 20.0, (lambda t: 0.0) if regen else None)
        assert run.status(20.0)['power_w'] == pytest.approx(30.0), 'the regen rail is not power drawn'
        run.end_task(20.0, 'succeeded')
    first, second = read_ledger(path)
    # Trapezoids over the 0.1 s samples: 6 W for 2 s plus the two 0.1 s ramps.
    assert first['regen_energy_j'] == pytest.approx(6.0 * 2.1, rel=1e-6)
    assert second['regen_energy_j'] == pytest.approx(0.0, abs=1e-9), 'per task, not since start'
    assert set(first['regen_rails']) == {'MOTORS_REGEN'} and 'MOTORS_REGEN' not in first['rails']
    assert first['regen_rails']['MOTORS_REGEN']['samples'] == 101
    without = read_ledger(str(tmp_path / 'plain.jsonl'))
    for with_regen, plain_record in zip((first, second), without):
        assert with_regen['energy_j'] == pytest.approx(300.0, rel=1e-6)
        assert with_regen['energy_j'] == plain_record['energy_j'], 'neither subtracted nor added'
        assert 'regen_energy_j' not in plain_record, 'no regen rail: no figure'


def test_a_silent_regen_rail_is_neither_estimated_nor_stale(xavier_profile, tmp_path):
    controller = make(xavier_profile, str(tmp_path / 'ledger.jsonl'), ['cpu', 'motors', 'MOTORS_REGEN'])
    controller.start_task('t1', 0.0, budget_j=2000.0)
    drive(controller, 0.0, 5.0, lambda t: 3.0 if t < 1.0 else None)   # published for 1 s, then silent
    assert not controller.status(5.0)['sensor_stale']
    record = controller.end_task(5.0, 'succeeded')
    assert record['regen_energy_j'] == pytest.approx(3.0 * 0.9, rel=1e-6)
    assert record['energy_j'] == pytest.approx(150.0, rel=1e-6)


def test_a_regen_sample_after_a_gap_adds_at_most_stale_after_s(xavier_profile, tmp_path):
    controller = make(xavier_profile, str(tmp_path / 'ledger.jsonl'), ['cpu', 'motors', 'MOTORS_REGEN'])
    controller.start_task('t1', 0.0, budget_j=2000.0)
    drive(controller, 0.0, 5.0, lambda t: 4.0 if t < 0.05 or t > 4.95 else None)   # at 0 s and 5 s only
    record = controller.end_task(5.0, 'succeeded')
    assert record['regen_energy_j'] == pytest.approx(4.0 * 0.5, rel=1e-6), 'a 5 s gap is not bridged'
