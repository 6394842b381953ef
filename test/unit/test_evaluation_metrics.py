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
            'oracle_energy_j': 990.0 if feasible else float('nan')}
    base.update(keys)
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


@pytest.mark.parametrize('ebu, ebu_feasible, overrun_rate, rtt, ratio, met', [
    (0.98, 0.975, 0.01, 1.16, 1.02, [True, True, True, True, True]),
    (1.01, 1.005, 0.03, 1.10, 1.05, [False, False, False, False, False]),
    (0.96, 0.95, 0.02, 1.15, 1.03, [False, False, True, True, True]),
    (0.977, 0.949, 0.02, 1.15, 1.03, [True, False, True, True, True]),
])
def test_target_checks(ebu, ebu_feasible, overrun_rate, rtt, ratio, met):
    summary = {'mean_ebu': ebu, 'mean_ebu_feasible': ebu_feasible, 'overrun_rate_feasible': overrun_rate,
               'mean_rtt': rtt, 'mean_time_ratio_oracle': ratio}
    checks = metrics.target_checks(summary)
    assert [check['met'] for check in checks] == met
    assert [check['measured'] for check in checks] == [ebu, ebu_feasible, overrun_rate, rtt, ratio]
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
