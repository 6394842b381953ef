"""RTT, EBU, overrun, budgets from EE, aggregates, target checks, and the ROS-comparison hook."""
import math

import pytest

from pecc_ros1.evaluation import metrics
from pecc_ros1.evaluation.ros_compare import compare_runs, comparison_markdown


def test_budgets_are_ee_means_times_the_factors():
    budgets = metrics.budgets_from_ee({('PT', 0.5): [1000.0, 1200.0], ('QU', 0.25): [3000.0]}, (1.0, 1.15, 1.3))
    assert budgets[('PT', 0.5, 'low')] == pytest.approx(1100.0)
    assert budgets[('PT', 0.5, 'medium')] == pytest.approx(1265.0)
    assert budgets[('PT', 0.5, 'high')] == pytest.approx(1430.0)
    assert budgets[('QU', 0.25, 'high')] == pytest.approx(3900.0)
    assert len(budgets) == 6


def test_budget_level_names():
    assert metrics.budget_level_names((1.0, 1.15, 1.3)) == ['low', 'medium', 'high']
    assert metrics.budget_level_names((0.9, 1.1)) == ['x0.9', 'x1.1']


def test_budgets_refuse_an_ee_without_energy():
    with pytest.raises(ValueError, match='PT'):
        metrics.budgets_from_ee({('PT', 0.5): []}, (1.0,))


def test_rtt_ebu_overrun():
    assert metrics.rtt(100.0, 80.0) == pytest.approx(1.25)
    assert metrics.ebu(1020.0, 1000.0) == pytest.approx(1.02)
    assert not metrics.overrun(1.02) and metrics.overrun(1.0201)
    assert math.isnan(metrics.rtt(100.0, 0.0)) and math.isnan(metrics.ebu(1.0, 0.0))


def row(controller='PECC-cal', ebu=1.0, rtt=1.1, feasible=True, ratio=1.0, duration_s=80.0, **keys):
    base = {'controller': controller, 'route': 'PT', 'budget_level': 'low', 'rd_des_m': 0.5, 'seed': 0,
            'ebu': ebu, 'rtt': rtt, 'overrun': metrics.overrun(ebu), 'feasible': feasible,
            'oracle_time_ratio': ratio if feasible else float('nan'), 'duration_s': duration_s,
            'energy_j': 1000.0 * ebu, 'succeeded': True, 'budget_j': 1000.0,
            'oracle_duration_s': duration_s / ratio if feasible else float('nan'),
            'oracle_energy_j': 990.0 if feasible else float('nan'),
            'dynamic_oracle_time_ratio': ratio if feasible else float('nan'), 'fastest_ebu': 1.2,
            'dynamic_oracle_ebu': 0.99 if feasible else float('nan')}
    base.update(keys)
    base.setdefault('dynamic_oracle_duration_s', base['oracle_duration_s'])
    return base


def test_summary_counts_overruns_over_feasible_runs_only():
    rows = [row(ebu=1.05, ratio=0.95), row(ebu=0.99, ratio=1.05), row(ebu=0.98, ratio=1.0),
            row(ebu=1.20, rtt=0.9, feasible=False)]
    summary = metrics.controller_summary(rows)
    assert summary['runs'] == 4 and summary['feasible_runs'] == 3
    assert summary['overrun_rate_feasible'] == pytest.approx(1.0 / 3.0)
    assert summary['overrun_rate_all'] == pytest.approx(0.5)
    assert summary['mean_ebu'] == pytest.approx((1.05 + 0.99 + 0.98 + 1.20) / 4)
    assert summary['mean_ebu_feasible'] == pytest.approx((1.05 + 0.99 + 0.98) / 3)
    assert summary['mean_time_ratio_oracle'] == pytest.approx(1.0)
    assert summary['mean_rtt'] == pytest.approx((1.1 * 3 + 0.9) / 4)


def test_summarize_keeps_the_controller_order():
    rows = [row('EE'), row('PECC-0'), row('EE')]
    summary = metrics.summarize(rows, ['PECC-0', 'EE', 'PECC-cal'])
    assert list(summary) == ['PECC-0', 'EE'] and summary['EE']['runs'] == 2


def test_setup_table_means_and_oracle_from_feasible_seeds():
    rows = [row('EE', duration_s=100.0, seed=0, ratio=1.25), row('EE', duration_s=90.0, seed=1, feasible=False),
            row('PECC-cal', duration_s=80.0, seed=0, ratio=1.0),
            row('PECC-cal', duration_s=85.0, seed=1, feasible=False)]
    table = metrics.setup_table(rows)
    cell = table[('PT', 'low', 0.5)]
    assert cell['EE']['duration_s'] == pytest.approx(95.0)
    assert cell['PECC-cal']['duration_s'] == pytest.approx(82.5)
    assert cell['oracle']['runs'] == 1 and cell['oracle']['duration_s'] == pytest.approx(80.0)


def test_setup_table_counts_overruns_on_feasible_seeds_only():
    rows = [row('PECC-cal', seed=0, ebu=1.05), row('PECC-cal', seed=1, ebu=1.2, feasible=False),
            row('PECC-cal', seed=2, ebu=0.99)]
    assert metrics.setup_table(rows)[('PT', 'low', 0.5)]['PECC-cal']['overruns'] == 1


def test_summary_counts_starts_at_the_fastest_pair_where_it_fits():
    pair = {'oracle_f_hz': 30.0, 'oracle_s_max_mps': 1.0}
    rows = [row(ebu=0.99, ratio=1.02, fastest_fits=True, first_f_hz=30.0, first_s_max_mps=1.0, **pair),
            row(ebu=1.04, ratio=1.10, fastest_fits=True, first_f_hz=10.0, first_s_max_mps=1.0, **pair),
            row(ebu=0.95, ratio=1.30, fastest_fits=False, first_f_hz=10.0, first_s_max_mps=0.5, **pair),
            row(ebu=1.30, feasible=False, fastest_fits=False)]
    summary = metrics.controller_summary(rows)
    assert summary['fastest_fits_runs'] == 2 and summary['started_fastest_rate'] == 0.5
    assert summary['mean_time_ratio_fastest'] == pytest.approx(1.06)
    assert summary['max_ebu_feasible'] == 1.04


def test_summary_splits_binding_runs_and_the_starts_with_a_margin():
    pair = {'oracle_f_hz': 30.0, 'oracle_s_max_mps': 1.0}
    rows = [row(ebu=0.90, fastest_fits=True, fastest_ebu=0.90, first_f_hz=30.0, first_s_max_mps=1.0, **pair),
            row(ebu=0.99, fastest_fits=True, fastest_ebu=0.99, first_f_hz=10.0, first_s_max_mps=1.0, **pair),
            row(ebu=0.97, ratio=1.02, dynamic_oracle_time_ratio=1.05, fastest_fits=False),
            row(ebu=1.01, ratio=1.00, dynamic_oracle_time_ratio=1.01, fastest_fits=False),
            row(ebu=1.30, feasible=False, fastest_fits=False)]
    summary = metrics.controller_summary(rows)
    assert summary['binding_runs'] == 2 and summary['mean_ebu_binding'] == pytest.approx(0.99)
    assert summary['fastest_fits_runs'] == 2 and summary['started_fastest_rate'] == 0.5
    # only the first fits with 3 % to spare (0.99 > 0.97), and it started on the fastest pair
    assert summary['fastest_fits_margin_runs'] == 1 and summary['started_fastest_rate_margin'] == 1.0
    assert summary['mean_time_ratio_dynamic_oracle'] == pytest.approx((1.0 + 1.0 + 1.05 + 1.01) / 4)


TARGETS = ('started', 'ebu_binding', 'overrun_rate', 'max_ebu', 'ratio', 'dynamic_ratio')


@pytest.mark.parametrize('values, met', [
    ((0.96, 0.985, 0.01, 1.04, 0.99, 1.005), [True] * 6),
    ((0.95, 0.98, 0.02, 1.05, 1.00, 1.01), [True] * 6),
    ((0.54, 0.968, 0.0256, 1.048, 1.0097, 1.02), [False, False, False, True, False, False]),
    ((float('nan'), 0.99, 0.03, 1.051, 1.001, 1.011), [False, True, False, False, False, False]),
])
def test_target_checks(values, met):
    measured = dict(zip(TARGETS, values))
    summary = {'started_fastest_rate_margin': measured['started'], 'fastest_fits_margin_runs': 3,
               'mean_ebu_binding': measured['ebu_binding'], 'binding_runs': 7,
               'overrun_rate_feasible': measured['overrun_rate'], 'max_ebu_feasible': measured['max_ebu'],
               'mean_time_ratio_oracle': measured['ratio'], 'mean_time_ratio_dynamic_oracle': measured['dynamic_ratio']}
    checks = metrics.target_checks(summary)
    assert [check['met'] for check in checks] == met
    assert [check['measured'] for check in checks[1:]] == list(values[1:])
    assert 'fastest RD-feasible pair from the start' in checks[0]['target'] and '3 runs' in checks[0]['target']
    assert '7 binding runs' in checks[1]['target'] and 'dynamic oracle' in checks[5]['target']
    assert [check['key'] for check in checks] == ['started_fastest', 'ebu_binding', 'overrun', 'max_ebu',
                                                  'time_oracle', 'time_dynamic_oracle']
    assert metrics.target_checks(None) == []


def test_compare_with_ros_runs_reports_relative_differences():
    in_process = [row(seed=0, duration_s=100.0), row(seed=1, duration_s=50.0)]
    ros = [row(seed=0, duration_s=102.0, ebu=1.01), row(seed=7, duration_s=10.0)]
    comparison = compare_runs(in_process, ros)
    assert comparison['compared'] == 1 and len(comparison['unmatched']) == 1
    assert comparison['runs'][0]['duration_s_rel_diff'] == pytest.approx(0.02)
    assert comparison['fields']['ebu']['max_abs_rel_diff'] == pytest.approx(0.01)
    assert 'duration_s' in '\n'.join(comparison_markdown(comparison))


def test_oracle_summary_uses_ees_feasible_rows():
    rows = [row('EE', mode='ee', seed=0, ee_duration_s=100.0, oracle_duration_s=80.0, oracle_energy_j=950.0),
            row('EE', mode='ee', seed=1, ee_duration_s=100.0, feasible=False),
            row('PECC-cal', mode='pecc_cal', seed=0, ee_duration_s=100.0, oracle_duration_s=80.0)]
    summary = metrics.oracle_summary(rows)
    assert summary['feasible_runs'] == 1
    assert summary['mean_rtt'] == pytest.approx(1.25) and summary['mean_ebu'] == pytest.approx(0.95)
    assert summary['ebu_ceiling'] == pytest.approx(1.0)  # the fastest pair does not fit: 1.0
    assert summary['binding_runs'] == 1 and summary['mean_ebu_binding'] == pytest.approx(0.95)


def test_oracle_summary_has_the_dynamic_oracle():
    rows = [row('EE', mode='ee', seed=0, ee_duration_s=100.0, oracle_duration_s=80.0, dynamic_oracle_duration_s=78.0,
                dynamic_oracle_ebu=1.0, fastest_fits=False),
            row('EE', mode='ee', seed=1, ee_duration_s=100.0, oracle_duration_s=50.0, dynamic_oracle_duration_s=50.0,
                dynamic_oracle_ebu=0.8, fastest_fits=True)]
    summary = metrics.oracle_summary(rows)
    assert summary['dynamic_mean_rtt'] == pytest.approx((100.0 / 78.0 + 2.0) / 2)
    assert summary['dynamic_mean_ebu_binding'] == pytest.approx(1.0)
    assert summary['dynamic_time_ratio_oracle'] == pytest.approx((78.0 / 80.0 + 1.0) / 2)


def test_ebu_ceiling_takes_the_fastest_pairs_ebu_where_it_fits_and_1_elsewhere():
    rows = [row('EE', mode='ee', seed=0, ee_duration_s=100.0, oracle_energy_j=800.0, fastest_fits=True),
            row('EE', mode='ee', seed=1, ee_duration_s=100.0, oracle_energy_j=990.0, fastest_fits=False),
            row('EE', mode='ee', seed=2, ee_duration_s=100.0, oracle_energy_j=900.0, fastest_fits=True)]
    budget_j = rows[0]['budget_j']
    assert metrics.ebu_ceiling(rows) == pytest.approx((800.0 / budget_j + 1.0 + 900.0 / budget_j) / 3.0)
    assert metrics.oracle_summary(rows)['ebu_ceiling'] == pytest.approx(metrics.ebu_ceiling(rows))
    assert math.isnan(metrics.ebu_ceiling([]))
