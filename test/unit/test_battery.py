"""Budgets from the battery: energy left from charge or percentage, the reserve, bad readings dropped."""
import math

import pytest

from pecc_ros1.battery import J_PER_WH, BatteryBudget, BatteryError, energy_from_reading

NAN = math.nan


def test_energy_from_charge_and_voltage():
    energy_j, full_j = energy_from_reading(24.0, 10.0, 20.0, 22.0, NAN)
    assert energy_j == pytest.approx(240.0 * J_PER_WH)
    assert full_j == pytest.approx(480.0 * J_PER_WH)  # capacity (last full) before design capacity


def test_energy_from_percentage_and_design_capacity():
    energy_j, full_j = energy_from_reading(24.0, NAN, NAN, 20.0, 0.25)
    assert energy_j == pytest.approx(120.0 * J_PER_WH) and full_j == pytest.approx(480.0 * J_PER_WH)


@pytest.mark.parametrize('reading, reason', [
    ((NAN, 10.0, 20.0, 20.0, 0.5), 'voltage'),
    ((0.0, 10.0, 20.0, 20.0, 0.5), 'voltage'),
    ((-24.0, 10.0, 20.0, 20.0, 0.5), 'voltage'),
    ((24.0, 10.0, 20.0, 20.0, 1.5), 'percentage'),
    ((24.0, 10.0, 20.0, 20.0, -0.1), 'percentage'),
    ((24.0, NAN, NAN, NAN, 0.5), 'capacity'),
    ((24.0, NAN, 20.0, 20.0, NAN), 'charge'),
])
def test_unusable_readings_say_why(reading, reason):
    with pytest.raises(BatteryError) as caught:
        energy_from_reading(*reading)
    assert caught.value.reason == reason


def test_budget_is_what_is_left_above_the_reserve_over_the_tasks_of_a_charge():
    budget = BatteryBudget(reserve_wh=40.0, tasks_per_charge=4.0)
    assert budget.on_reading(10.0, 24.0, 10.0, 20.0, 20.0, NAN)
    assert budget.available_j(10.0) == pytest.approx(200.0 * J_PER_WH)
    assert budget.budget_j(10.0) == pytest.approx(50.0 * J_PER_WH)


def test_a_fraction_reserve_is_of_the_full_pack_and_the_larger_reserve_wins():
    budget = BatteryBudget(reserve_wh=10.0, reserve_fraction=0.25)
    budget.on_reading(0.0, 24.0, 10.0, 20.0, NAN, NAN)
    assert budget.reserve_j() == pytest.approx(120.0 * J_PER_WH)
    no_capacity = BatteryBudget(reserve_fraction=0.25)
    no_capacity.on_reading(0.0, 24.0, 10.0, NAN, NAN, NAN)
    assert no_capacity.reserve_j() == pytest.approx(60.0 * J_PER_WH)  # of the energy left


def test_at_or_below_the_reserve_there_is_no_budget():
    budget = BatteryBudget(reserve_wh=300.0)
    budget.on_reading(0.0, 24.0, 10.0, 20.0, 20.0, NAN)
    assert budget.available_j(0.0) == 0.0 and budget.budget_j(0.0) is None


def test_bad_readings_are_dropped_counted_and_keep_the_last_good_one():
    budget = BatteryBudget()
    assert budget.problem(0.0) == 'no usable battery reading yet'
    assert not budget.on_reading(0.0, NAN, 10.0, 20.0, 20.0, NAN)
    assert budget.budget_j(0.0) is None
    assert 'last dropped: voltage nan V' in budget.problem(0.0)
    assert budget.on_reading(1.0, 24.0, 10.0, 20.0, 20.0, NAN)
    assert not budget.on_reading(2.0, 24.0, 10.0, 20.0, 20.0, 7.0)
    assert not budget.on_reading(3.0, 0.0, 10.0, 20.0, 20.0, NAN)
    assert dict(budget.dropped) == {'voltage': 2, 'percentage': 1} and budget.dropped_total == 3
    assert budget.accepted == 1 and budget.budget_j(3.0) == pytest.approx(240.0 * J_PER_WH)


def test_a_silent_battery_gives_no_budget():
    budget = BatteryBudget(timeout_s=30.0)
    budget.on_reading(0.0, 24.0, 10.0, 20.0, 20.0, NAN)
    assert budget.budget_j(30.0) is not None
    assert budget.budget_j(30.5) is None
    assert budget.problem(30.5) == 'the battery has been silent for 30.5 s (more than 30.0 s)'


@pytest.mark.parametrize('kwargs', [{'reserve_wh': -1.0}, {'reserve_wh': NAN}, {'reserve_fraction': 1.0},
                                    {'reserve_fraction': -0.1}, {'tasks_per_charge': 0.5},
                                    {'tasks_per_charge': math.inf}, {'timeout_s': 0.0}])
def test_bad_settings_are_value_errors(kwargs):
    with pytest.raises(ValueError):
        BatteryBudget(**kwargs)
