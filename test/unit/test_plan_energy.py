"""The remaining plan coloured by predicted energy against E_avail, and where the budget runs out."""
import math

import numpy as np
import pytest

from pecc_ros1.plan_energy import (GREEN, GREY, RED, YELLOW, colour_of, colours, cumulative_fractions, plan_tail,
                                   run_out_point)

L_PLAN = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0)]


def test_the_tail_starts_remaining_metres_from_the_end():
    tail = plan_tail(L_PLAN, 12.5)
    assert tail.tolist() == [[7.5, 0.0], [10.0, 0.0], [10.0, 10.0]]
    assert plan_tail(L_PLAN, 4.0).tolist() == [[10.0, 6.0], [10.0, 10.0]]
    assert plan_tail(L_PLAN, 25.0).tolist() == [list(p) for p in L_PLAN]
    assert plan_tail(L_PLAN, 0.0).tolist() == [[10.0, 10.0], [10.0, 10.0]]


def test_fractions_are_the_cumulative_energy_over_what_is_left():
    tail = plan_tail(L_PLAN, 20.0)
    fractions = cumulative_fractions(tail, 10.0, 150.0)
    assert fractions == pytest.approx([0.0, 100.0 / 150.0, 200.0 / 150.0])
    assert cumulative_fractions(tail, None, 150.0) is None
    spent = cumulative_fractions(tail, 10.0, -5.0)
    assert spent[0] == 0.0 and np.all(np.isinf(spent[1:]))


def test_colours_run_green_to_yellow_then_red_past_the_budget():
    assert colour_of(0.0) == GREEN and colour_of(1.0) == YELLOW
    assert colour_of(0.5) == (0.5, 1.0, 0.0)
    assert colour_of(1.0001) == RED and colour_of(math.inf) == RED
    assert colours(None, 3) == [GREY] * 3


def test_the_run_out_point_is_where_the_energy_reaches_what_is_left():
    tail = plan_tail(L_PLAN, 20.0)
    assert run_out_point(tail, cumulative_fractions(tail, 10.0, 150.0)) == pytest.approx((10.0, 5.0))
    assert run_out_point(tail, cumulative_fractions(tail, 10.0, 250.0)) is None
    assert run_out_point(tail, cumulative_fractions(tail, 10.0, 0.0)) == pytest.approx((0.0, 0.0))
    assert run_out_point(tail, None) is None
