"""ros_eval's ROS-free part: which in-process setups go through ROS, and the rows it makes of ROS runs."""
import math

import pytest

from pecc_ros1.evaluation.ros_compare import compare_runs
from pecc_ros1.ros.tools.ros_eval import SETUP_FIELDS, pick_setups, ros_row


def _row(controller, seed, energy_j=2000.0, duration_s=80.0, budget_j=2500.0, route='RS'):
    return {'controller': controller, 'mode': controller.lower(), 'route': route, 'rd_des_m': 0.5,
            'budget_level': 'medium', 'budget_j': budget_j, 'seed': seed, 'duration_s': duration_s,
            'energy_j': energy_j, 'ebu': energy_j / budget_j}


def test_setups_go_round_robin_over_the_controllers():
    rows = [_row(c, s) for s in range(3) for c in ('EE', 'PECC-0', 'PECC-cal')]
    picked = pick_setups(rows, 4)
    assert [(p['controller'], p['seed']) for p in picked] == [('EE', 0), ('PECC-0', 0), ('PECC-cal', 0), ('EE', 1)]
    assert set(picked[0]) == set(SETUP_FIELDS)
    assert len(pick_setups(rows, 50)) == len(rows)


def test_each_controller_s_setups_spread_over_the_routes():
    rows = [_row(c, s, route=r) for r in ('RS', 'PT') for s in range(2) for c in ('EE', 'PECC-0')]
    picked = pick_setups(rows, 4)
    assert [(p['controller'], p['route'], p['seed']) for p in picked] == [
        ('EE', 'RS', 0), ('PECC-0', 'RS', 0), ('EE', 'PT', 0), ('PECC-0', 'PT', 0)]


def test_a_ros_row_matches_its_twin_and_measures_against_the_setup_budget():
    twin = _row('PECC-0', 3, energy_j=2400.0, duration_s=70.0)
    setup = pick_setups([twin], 1)[0]
    row = ros_row(setup, {'true_energy_j': 2412.0, 'duration_s': 70.7, 'distance_m': 71.0, 'plan_version': 2},
                  {'energy_j': 2415.0, 'decisions': [{}, {}]}, 'succeeded')
    assert row['ebu'] == pytest.approx(2412.0 / 2500.0) and row['decisions'] == 2 and row['succeeded']
    comparison = compare_runs([twin], [row])
    assert comparison['compared'] == 1
    assert comparison['fields']['energy_j']['max_abs_rel_diff'] == pytest.approx(12.0 / 2400.0)
    assert comparison['fields']['duration_s']['max_abs_rel_diff'] == pytest.approx(0.01)


def test_a_ros_run_without_records_is_nan_not_a_crash():
    row = ros_row(pick_setups([_row('EE', 1)], 1)[0], None, None, 'state 4')
    assert not row['succeeded'] and math.isnan(row['energy_j']) and math.isnan(row['ebu'])
