"""The in-process runner and the grid: budgets from EE, per-run metrics, the shared oracle, reproducibility."""
import math

import pytest

from pecc_ros1.decide import choose_ee
from pecc_ros1.evaluation import grid, metrics
from pecc_ros1.evaluation.backend import SimBackend
from pecc_ros1.evaluation.oracle import candidate_pairs, dynamic_oracle_choice, oracle_choice, simulate_candidates
from pecc_ros1.evaluation.runner import carried_power_ratio, run_task
from pecc_ros1.policy import Settings
from pecc_ros1.profile import Profile

from test_evaluation_fakes import FakeBackend, fake_profile

TINY = dict(routes=('A', 'B'), rd_des_m=(0.31,), budget_factors=(1.0, 1.3), seeds=2, seed_offset=3,
            controllers=('ee', 'pecc0', 'pecc_cal'))


@pytest.fixture(scope='module')
def tiny_result():
    return grid.run_grid(grid.GridSpec(**TINY), fake_profile(), backend=FakeBackend(), jobs=1)


def test_runner_drives_the_fake_robot_to_the_goal_under_the_controller():
    profile = fake_profile()
    run = run_task(FakeBackend(), 'A', 4, profile, Settings(mode='ee', rd_des_m=0.31), 1000.0)
    ee = choose_ee(profile, 0.31)
    assert run.succeeded and run.decisions == 1
    assert (run.first_f_hz, run.first_s_max_mps) == (ee.f_hz, ee.s_max_mps)
    assert run.distance_m == pytest.approx(44.0)
    # The controller's meter integrates the noisy rails; the judged energy is the true one.
    assert run.metered_energy_j == pytest.approx(run.energy_j, rel=0.01)
    assert run.plans == 2  # the detour's replan reached the controller


def test_a_constant_pair_run_through_the_controller_is_the_oracles_run_of_that_pair():
    # On the real simulator: the robot is built at the first decision, so EE's run and the fixed-pair
    # run of EE's pair are the same physics (only the sensor noise the controller sees differs).
    profile = Profile.from_csv(_default_profile_path())
    run = run_task(SimBackend(), 'RS', 0, profile, Settings(mode='ee', rd_des_m=0.5), 1e9)
    fixed = SimBackend().run_pair('RS', 0, run.first_f_hz, run.first_s_max_mps)
    assert run.succeeded and fixed.succeeded
    assert run.duration_s == pytest.approx(fixed.duration_s, rel=1e-6)
    assert run.energy_j == pytest.approx(fixed.energy_j, rel=1e-6)
    assert run.metered_energy_j == pytest.approx(run.energy_j, rel=0.02)


def _default_profile_path():
    from pecc_ros1.profile import default_profile_path
    return default_profile_path()


def test_grid_rows_cover_every_setup_seed_and_controller(tiny_result):
    rows = tiny_result.rows
    assert len(rows) == 2 * 1 * 2 * 2 * 3
    assert {row['controller'] for row in rows} == {'EE', 'PECC-0', 'PECC-cal'}
    assert {row['seed'] for row in rows} == {3, 4}
    assert list(tiny_result.summary) == ['EE', 'PECC-0', 'PECC-cal']


def test_budgets_come_from_ees_mean_energy(tiny_result):
    for route in ('A', 'B'):
        ee = [row for row in tiny_result.rows if row['controller'] == 'EE' and row['route'] == route
              and row['budget_level'] == 'x1']
        mean_j = sum(row['energy_j'] for row in ee) / len(ee)
        assert tiny_result.budgets_j[(route, 0.31, 'x1')] == pytest.approx(mean_j)
        assert tiny_result.budgets_j[(route, 0.31, 'x1.3')] == pytest.approx(1.3 * mean_j)


def test_run_metrics_are_computed_against_ee_and_the_oracle(tiny_result):
    by_key = {}
    for row in tiny_result.rows:
        by_key[(row['route'], row['budget_level'], row['seed'], row['controller'])] = row
    profile = fake_profile()
    for (route, level, seed, controller), row in by_key.items():
        ee = by_key[(route, level, seed, 'EE')]
        assert row['rtt'] == pytest.approx(ee['duration_s'] / row['duration_s'])
        assert row['ebu'] == pytest.approx(row['energy_j'] / row['budget_j'])
        assert row['overrun'] == (row['ebu'] > metrics.OVERRUN_EBU)
        candidates = simulate_candidates(FakeBackend(), route, seed, profile, 0.31)
        best = oracle_choice(candidates, row['budget_j'])
        assert row['feasible'] == (best is not None)
        fastest = min((run for run in candidates if run.succeeded), key=lambda run: run.duration_s)
        assert row['fastest_fits'] == (fastest.energy_j <= row['budget_j'])
        assert row['fastest_ebu'] == pytest.approx(fastest.energy_j / row['budget_j'])
        dynamic = dynamic_oracle_choice(candidates, row['budget_j'])
        if best is not None:
            assert row['oracle_duration_s'] == pytest.approx(best.duration_s)
            assert row['oracle_time_ratio'] == pytest.approx(row['duration_s'] / best.duration_s)
            assert row['dynamic_oracle_duration_s'] == pytest.approx(dynamic.duration_s)
            assert row['dynamic_oracle_ebu'] == pytest.approx(dynamic.energy_j / row['budget_j'])
            assert row['dynamic_oracle_time_ratio'] == pytest.approx(row['duration_s'] / dynamic.duration_s)
        else:
            assert math.isnan(row['oracle_time_ratio']) and dynamic is None
            assert math.isnan(row['dynamic_oracle_time_ratio']) and math.isnan(row['dynamic_oracle_ebu'])
        assert row['oracle_candidates'] == len(candidate_pairs(profile, 0.31))
    assert all(row['rtt'] == 1.0 for row in tiny_result.rows if row['controller'] == 'EE')


def test_the_oracle_is_simulated_once_per_route_rd_and_seed():
    backend = FakeBackend()
    spec = grid.GridSpec(**TINY)
    grid.run_grid(spec, fake_profile(), backend=backend, jobs=1)
    # The counter lives in this process with jobs 1: every budget shares the same candidate runs.
    candidates = len(candidate_pairs(fake_profile(), 0.31))
    assert backend.pair_runs == len(spec.routes) * len(spec.rd_des_m) * spec.seeds * candidates


def test_results_are_reproducible_per_seed_and_with_two_jobs(tiny_result):
    again = grid.run_grid(grid.GridSpec(**TINY), fake_profile(), backend=FakeBackend(), jobs=2)
    assert _comparable(again.rows) == _comparable(tiny_result.rows)
    # A run depends only on its own route, seed, settings and budget: redone alone, it is the same.
    profile = fake_profile()
    for row in tiny_result.rows[::5]:
        alone = run_task(FakeBackend(), row['route'], row['seed'], profile,
                         grid.GridSpec(**TINY).settings(row['mode'], row['rd_des_m']),
                         row['budget_j'] if row['mode'] != 'ee' else grid.EE_NOMINAL_BUDGET_J)
        assert (alone.duration_s, alone.energy_j, alone.metered_energy_j) == (
            row['duration_s'], row['energy_j'], row['metered_energy_j'])


def _comparable(rows):
    return [tuple((key, 'nan' if isinstance(value, float) and math.isnan(value) else value)
                  for key, value in row.items()) for row in rows]


def test_grid_spec_validates_its_values():
    with pytest.raises(ValueError, match='turbo'):
        grid.GridSpec(controllers=('ee', 'turbo'))
    with pytest.raises(ValueError, match='seeds'):
        grid.GridSpec(seeds=0)
    with pytest.raises(ValueError, match='repeated'):
        grid.GridSpec(rd_des_m=(0.5, 0.5))
    with pytest.raises(ValueError, match='unknown route'):
        grid.run_grid(grid.GridSpec(routes=('Z',), seeds=1), fake_profile(), backend=FakeBackend(), jobs=1)
    spec = grid.GridSpec(controllers=('pecc_cal',), seeds=3, seed_offset=10)
    assert spec.modes_to_run == ['ee', 'pecc_cal'] and spec.seed_list == [10, 11, 12]
    assert grid.controller_label('pecc_delta', 10.0) == 'PECC-10'


def test_carry_runs_pecc_cal_again_as_the_task_after_a_warm_up(tiny_result):
    profile, spec = fake_profile(), grid.GridSpec(carry=True, **TINY)
    result = grid.run_grid(spec, profile, backend=FakeBackend(), jobs=1)
    first = [row for row in result.rows if row['task'] == grid.FIRST_TASK]
    later = [row for row in result.rows if row['task'] == grid.LATER_TASK]
    # The first tasks are the grid's without carry; only PECC-cal carries a ratio, so only it runs again.
    assert _comparable(first) == _comparable([dict(row) for row in tiny_result.rows])
    assert list(result.summary) == ['EE', 'PECC-0', 'PECC-cal', 'PECC-cal later']
    assert len(later) == len([row for row in first if row['mode'] == 'pecc_cal'])
    assert {(row['controller'], row['mode']) for row in later} == {('PECC-cal later', 'pecc_cal')}
    rd, level = spec.warm_up_setup()
    for row in later:
        # The ratio pecc_node carries out of the cell's warm-up task, on a seed the grid does not drive.
        ratio = carried_power_ratio(FakeBackend(), row['route'], row['seed'] + grid.WARM_UP_SEED_OFFSET, profile,
                                    spec.settings('pecc_cal', rd), result.budgets_j[(row['route'], rd, level)])
        assert row['power_ratio_prior'] == ratio and ratio != 1.0
        again = run_task(FakeBackend(), row['route'], row['seed'], profile, spec.settings('pecc_cal', row['rd_des_m']),
                         row['budget_j'], power_ratio_prior=ratio)
        assert (row['duration_s'], row['energy_j']) == (again.duration_s, again.energy_j)
    assert all(row['power_ratio_prior'] == 1.0 for row in first)
    # The fake robot draws less than its profile: a later task starts faster somewhere.
    by_cell = dict(((row['route'], row['seed'], row['budget_level']), row)
                   for row in first if row['mode'] == 'pecc_cal')
    assert any(row['duration_s'] < by_cell[(row['route'], row['seed'], row['budget_level'])]['duration_s']
               for row in later)
    assert 'warm_up' in result.phase_wall_s and spec.as_dict()['carry'] is True
    assert grid.GridSpec(carry=True, controllers=('ee', 'pecc0')).later_modes == []
