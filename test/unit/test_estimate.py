"""The task estimate: EE and fastest pairs, the Pareto curve, PECC-cal at a budget, the task's model."""
import math

import numpy as np
import pytest

from pecc_ros1.decide import choose_ee
from pecc_ros1.estimate import (PARETO_POINTS, SOURCE_PRIOR, SOURCE_TASK, estimate_task, hull_time_s,
                                route_model)
from pecc_ros1.policy import ControlState, Settings, make_policy

SETTINGS = Settings(mode='pecc_cal', rd_des_m=0.5)


def test_ee_is_the_ee_modes_pair_priced_by_the_prior_model(xavier_profile):
    estimate = estimate_task(xavier_profile, SETTINGS, 100.0)
    ee = choose_ee(xavier_profile, 0.5)
    assert (estimate.ee.f_hz, estimate.ee.s_max_mps) == (ee.f_hz, ee.s_max_mps)
    model, growth, source = route_model(xavier_profile)
    path_m = 100.0 + growth.expected_extra_m(100.0)
    assert estimate.expected_extra_m == pytest.approx(path_m - 100.0) and estimate.expected_extra_m > 0.0
    tau = model.time_per_m()
    assert estimate.ee.time_s == pytest.approx(tau[ee.pair_index] * path_m)
    assert estimate.ee.energy_j == pytest.approx(model.j_per_m(tau)[ee.pair_index] * path_m)
    assert estimate.source == source == SOURCE_PRIOR


def test_the_pareto_curve_runs_from_the_fastest_to_the_least_energy(xavier_profile):
    estimate = estimate_task(xavier_profile, SETTINGS, 100.0)
    times = [t for t, _ in estimate.pareto]
    energies = [e for _, e in estimate.pareto]
    assert 2 < len(estimate.pareto) <= PARETO_POINTS
    assert times == sorted(times) and energies == sorted(energies, reverse=True)
    assert estimate.pareto[0] == pytest.approx((estimate.fastest.time_s, estimate.fastest.energy_j))
    assert estimate.fastest.rd_m <= 0.5
    assert estimate.least_energy_j <= estimate.ee.energy_j
    assert estimate.fastest.time_s < estimate.ee.time_s


def test_time_and_energy_scale_with_the_plan_length(xavier_profile):
    short, long = estimate_task(xavier_profile, SETTINGS, 50.0), estimate_task(xavier_profile, SETTINGS, 100.0)
    ratio = (100.0 + long.expected_extra_m) / (50.0 + short.expected_extra_m)
    assert long.ee.energy_j == pytest.approx(ratio * short.ee.energy_j)
    assert long.fastest.time_s == pytest.approx(ratio * short.fastest.time_s)


def test_a_budget_below_the_least_energy_is_insufficient_and_says_what_would_do(xavier_profile):
    estimate = estimate_task(xavier_profile, SETTINGS, 100.0)
    low = estimate_task(xavier_profile, SETTINGS, 100.0, budget_j=0.9 * estimate.least_energy_j)
    assert low.budget_insufficient
    assert low.least_budget_j == pytest.approx(estimate.least_energy_j)
    assert low.cal_ebu == pytest.approx(1.0 / 0.9)
    assert low.cal_time_s == pytest.approx(estimate.pareto[-1][0])
    enough = estimate_task(xavier_profile, SETTINGS, 100.0, budget_j=estimate.least_energy_j)
    assert not enough.budget_insufficient and enough.cal_ebu == pytest.approx(1.0)


def test_a_generous_budget_buys_the_fastest_pair(xavier_profile):
    estimate = estimate_task(xavier_profile, SETTINGS, 100.0)
    rich = estimate_task(xavier_profile, SETTINGS, 100.0, budget_j=2.0 * estimate.fastest.energy_j)
    assert rich.cal_time_s == pytest.approx(estimate.fastest.time_s)
    assert rich.cal_ebu == pytest.approx(0.5)


def test_a_budget_between_buys_a_time_between(xavier_profile):
    estimate = estimate_task(xavier_profile, SETTINGS, 100.0)
    middle_j = 0.5 * (estimate.least_energy_j + estimate.fastest.energy_j)
    priced = estimate_task(xavier_profile, SETTINGS, 100.0, budget_j=middle_j)
    assert estimate.fastest.time_s < priced.cal_time_s < estimate.pareto[-1][0]
    assert priced.cal_ebu == pytest.approx(1.0)
    margin = estimate_task(xavier_profile, SETTINGS.copy(cal_margin=0.1), 100.0, budget_j=middle_j)
    assert margin.cal_ebu == pytest.approx(0.9) and margin.cal_time_s > priced.cal_time_s


def test_the_hull_interpolates_between_its_corners_and_skips_what_is_above_it():
    curve = [(10.0, 300.0), (14.0, 200.0), (30.0, 100.0)]  # (time s, energy J); (14, 200) below the chord
    assert hull_time_s(curve, 250.0) == pytest.approx(12.0)
    assert hull_time_s(curve, 400.0) == 10.0
    assert math.isnan(hull_time_s(curve, 50.0))
    above = [(10.0, 300.0), (25.0, 200.0), (30.0, 100.0)]  # (25, 200) above the chord from 100 J to 300 J
    assert hull_time_s(above, 200.0) == pytest.approx(20.0)


def test_during_a_pecc_cal_task_its_learnt_model_prices_without_changing_it(xavier_profile):
    policy = make_policy(xavier_profile, SETTINGS)
    for second in range(0, 60):  # driving at half the speed the profile expects, twice its power
        state = ControlState(float(second), 3000.0, 40.0 * second, 100.0 - 0.3 * second, 0.3 * second)
        policy.update(state)
    before = (policy.model.time_per_m().copy(), policy.current, len(policy.decisions))
    learnt = estimate_task(xavier_profile, SETTINGS, 100.0, budget_j=3000.0, policy=policy)
    prior = estimate_task(xavier_profile, SETTINGS, 100.0, budget_j=3000.0)
    assert learnt.source == SOURCE_TASK
    assert learnt.ee.time_s > 1.5 * prior.ee.time_s and learnt.ee.energy_j > prior.ee.energy_j
    assert np.array_equal(policy.model.time_per_m(), before[0])
    assert (policy.current, len(policy.decisions)) == before[1:]


def test_no_rd_feasible_pair_prices_ee_s_fallback_and_says_so(xavier_profile):
    estimate = estimate_task(xavier_profile, Settings(rd_des_m=0.0), 10.0, budget_j=1000.0)
    assert not estimate.rd_feasible
    assert estimate.pareto == [(estimate.ee.time_s, estimate.ee.energy_j)]
    assert estimate.fastest.as_dict() == estimate.ee.as_dict()


@pytest.mark.parametrize('length_m, budget_j', [(math.nan, None), (-1.0, None), (math.inf, None),
                                                (10.0, 0.0), (10.0, math.nan), (10.0, -5.0)])
def test_bad_inputs_are_value_errors(xavier_profile, length_m, budget_j):
    with pytest.raises(ValueError):
        estimate_task(xavier_profile, SETTINGS, length_m, budget_j)


def test_as_dict_is_plain_data(xavier_profile):
    record = estimate_task(xavier_profile, SETTINGS, 10.0, budget_j=500.0).as_dict()
    assert record['ee']['energy_j'] > 0 and isinstance(record['pareto'][0], list)
    assert record['budget_j'] == 500.0 and record['source'] == SOURCE_PRIOR


def test_the_power_ratio_carried_from_the_last_task_scales_every_energy_not_the_time(xavier_profile):
    # A robot that drew 1.2 x its profile on its last task: every pair costs 1.2 x, at the same speed.
    settings = Settings(rd_des_m=0.5)
    nominal = estimate_task(xavier_profile, settings, 80.0)
    dearer = estimate_task(xavier_profile, settings, 80.0, power_ratio_prior=1.2)
    assert dearer.ee.energy_j == pytest.approx(1.2 * nominal.ee.energy_j)
    assert dearer.least_energy_j == pytest.approx(1.2 * nominal.least_energy_j)
    assert dearer.fastest.time_s == pytest.approx(nominal.fastest.time_s)
    assert dearer.source == SOURCE_PRIOR
