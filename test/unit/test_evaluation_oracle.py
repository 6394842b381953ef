"""The hindsight oracles: RD-feasible Pareto candidates, the fastest run within budget, the fastest split."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pecc_ros1.evaluation.backend import PairRun
from pecc_ros1.evaluation.oracle import (candidate_pairs, dynamic_oracle_choice, oracle_choice, pareto_indices,
                                         predicted_energy_per_m, predicted_time_per_m, simulate_candidates)
from pecc_ros1.profile import Profile

from test_evaluation_fakes import FakeBackend, fake_profile


def test_pareto_keeps_only_pairs_nobody_beats_on_both():
    time = np.array([1.0, 2.0, 1.5, 1.0, 3.0, 2.0])
    energy = np.array([5.0, 3.0, 4.5, 6.0, 2.0, 3.5])
    # 3 is beaten by 0 (same time, more energy); 5 by 1 (same time, more energy).
    assert pareto_indices(time, energy, range(6)) == [0, 2, 1, 4]
    assert pareto_indices(time, energy, [3, 5]) == [3, 5]
    assert pareto_indices(time, energy, []) == []


def test_pareto_drops_exact_duplicates_and_infinite_predictions():
    time = np.array([1.0, 1.0, np.inf])
    energy = np.array([2.0, 2.0, 1.0])
    assert pareto_indices(time, energy, range(3)) == [0]


def test_candidates_are_rd_feasible_and_use_the_average_speed_column():
    profile = fake_profile()
    assert np.allclose(predicted_time_per_m(profile), 1.0 / profile.pair_s_max_mps)
    assert np.allclose(predicted_energy_per_m(profile), profile.pair_j_per_m)
    with_speed = fake_profile(with_avg_speed=True)
    assert np.allclose(predicted_time_per_m(with_speed), 1.0 / (0.95 * with_speed.pair_s_max_mps))
    candidates = candidate_pairs(profile, 0.31)
    assert candidates and all(profile.pair_rd_m[i] <= 0.31 for i in candidates)
    # RD 0.31 allows 1 GHz up to 1.5 m/s and 2 GHz at every cap. (1 GHz, 1.0) is the cheapest; at
    # 1.5 m/s, 1 GHz is as fast as 2 GHz and cheaper; only 2 m/s needs 2 GHz. (1 GHz, 0.5) is slower
    # and dearer than (1 GHz, 1.0): dominated.
    pairs = [(profile.pair_f_hz[i], profile.pair_s_max_mps[i]) for i in candidates]
    assert pairs == [(2e9, 2.0), (1e9, 1.5), (1e9, 1.0)]
    assert [(profile.pair_f_hz[i], profile.pair_s_max_mps[i]) for i in candidate_pairs(profile, 0.5)] == [
        (1e9, 2.0), (1e9, 1.5), (1e9, 1.0)]
    assert candidate_pairs(profile, 0.01) == []


def test_oracle_picks_the_fastest_run_within_budget():
    runs = [PairRun(2e9, 2.0, 50.0, 1300.0, True), PairRun(1e9, 1.5, 60.0, 1000.0, True),
            PairRun(1e9, 1.0, 80.0, 900.0, True), PairRun(1e9, 0.5, 120.0, 950.0, True),
            PairRun(2e9, 1.8, 40.0, 800.0, False)]  # did not reach the goal: never the oracle
    assert oracle_choice(runs, 1000.0).s_max_mps == 1.5
    assert oracle_choice(runs, 999.0).s_max_mps == 1.0
    assert oracle_choice(runs, 5000.0).s_max_mps == 2.0
    assert oracle_choice(runs, 899.0) is None
    tie = [PairRun(1e9, 1.0, 80.0, 900.0, True), PairRun(2e9, 1.0, 80.0, 850.0, True)]
    assert oracle_choice(tie, 1000.0).energy_j == 850.0


def test_each_candidate_is_simulated_once():
    backend = FakeBackend()
    profile = fake_profile()
    runs = simulate_candidates(backend, 'A', 3, profile, 0.3)
    assert backend.pair_runs == len(candidate_pairs(profile, 0.3)) == len(runs)
    assert all(run.succeeded for run in runs)
    # On the fake route a faster cap is faster and, here, costs more: the oracle's choice moves with the budget.
    by_time = sorted(runs, key=lambda run: run.duration_s)
    assert oracle_choice(runs, by_time[0].energy_j) == by_time[0]
    assert oracle_choice(runs, by_time[-1].energy_j - 1e-6) is None or oracle_choice(
        runs, by_time[-1].energy_j - 1e-6).energy_j < by_time[-1].energy_j


def test_oracle_on_a_hand_made_profile():
    # Three caps at one frequency: 1 m/s 10 W, 2 m/s 30 W, 3 m/s 100 W; RD = s / 4.
    profile = Profile([1e9], [1.0, 2.0, 3.0], np.array([[10.0, 30.0, 100.0]]), np.array([[0.25, 0.5, 0.75]]))
    assert candidate_pairs(profile, 0.6) == [1, 0]
    assert candidate_pairs(profile, 1.0) == [2, 1, 0]


# The dynamic oracle -------------------------------------------------------------------------------------
def test_dynamic_oracle_splits_the_path_between_two_pairs_by_hand():
    # A 100 m path. Slow pair: 1 m/s at 8 J/m (100 s, 800 J); fast pair: 2 m/s at 12 J/m (50 s, 1200 J).
    # Budget 1000 J: x d 12 + (1 - x) d 8 = 1000 gives x = 1/2: 50 m fast (25 s) + 50 m slow (50 s) = 75 s.
    # The constant-pair oracle can only drive the slow pair (100 s); a dearer, slower pair is never used.
    slow, fast = PairRun(1e9, 1.0, 100.0, 800.0, True), PairRun(2e9, 2.0, 50.0, 1200.0, True)
    runs = [fast, slow, PairRun(2e9, 1.0, 100.0, 1000.0, True)]
    mix = dynamic_oracle_choice(runs, 1000.0)
    assert mix.duration_s == pytest.approx(75.0) and mix.energy_j == pytest.approx(1000.0)
    assert [(run, pytest.approx(x)) for run, x in mix.shares] == [(slow, 0.5), (fast, 0.5)]
    assert oracle_choice(runs, 1000.0) == slow
    # 900 J: a quarter of the path fast, 87.5 s.
    assert dynamic_oracle_choice(runs, 900.0).duration_s == pytest.approx(87.5)


def test_dynamic_oracle_skips_a_pair_inside_the_hull_and_runs_that_failed():
    # (1000 J, 90 s) lies above the chord from (800, 100) to (1200, 50), which passes (1000, 75): never used.
    slow, fast = PairRun(1e9, 1.0, 100.0, 800.0, True), PairRun(2e9, 2.0, 50.0, 1200.0, True)
    inside, failed = PairRun(1e9, 1.5, 90.0, 1000.0, True), PairRun(2e9, 1.5, 10.0, 900.0, False)
    mix = dynamic_oracle_choice([slow, inside, fast, failed], 1000.0)
    assert mix.duration_s == pytest.approx(75.0) and [run for run, _ in mix.shares] == [slow, fast]
    # (1000 J, 70 s) lies below it: the split is then between it and a neighbour.
    below = PairRun(1e9, 1.5, 70.0, 1000.0, True)
    assert dynamic_oracle_choice([slow, below, fast], 1100.0).duration_s == pytest.approx(60.0)
    assert dynamic_oracle_choice([slow, below, fast], 1000.0).shares == ((below, 1.0),)


def test_dynamic_oracle_is_infeasible_exactly_where_the_constant_one_is():
    runs = [PairRun(1e9, 1.0, 100.0, 800.0, True), PairRun(2e9, 2.0, 50.0, 1200.0, True)]
    assert dynamic_oracle_choice(runs, 799.0) is None and oracle_choice(runs, 799.0) is None
    assert dynamic_oracle_choice(runs, 800.0).shares == ((runs[0], 1.0),)
    assert dynamic_oracle_choice([], 1e9) is None
    assert dynamic_oracle_choice([PairRun(1e9, 1.0, 10.0, 10.0, False)], 1e9) is None


def test_dynamic_oracle_with_an_ample_budget_is_the_fastest_pair():
    runs = [PairRun(2e9, 2.0, 50.0, 1300.0, True), PairRun(1e9, 1.5, 60.0, 1000.0, True),
            PairRun(1e9, 1.0, 80.0, 900.0, True), PairRun(2e9, 2.0, 50.0, 1400.0, True)]
    for budget_j in (1300.0, 1500.0, math.inf):
        mix = dynamic_oracle_choice(runs, budget_j)
        assert mix.shares == ((runs[0], 1.0),) and (mix.duration_s, mix.energy_j) == (50.0, 1300.0)


_RUNS = st.lists(st.tuples(st.floats(1.0, 500.0), st.floats(100.0, 5000.0), st.booleans()), min_size=1, max_size=8)


def _pair_runs(points):
    return [PairRun(1e9, 0.1 * (index + 1), duration_s, energy_j, succeeded)
            for index, (duration_s, energy_j, succeeded) in enumerate(points)]


@settings(max_examples=300, deadline=None)
@given(points=_RUNS, budget_j=st.floats(50.0, 6000.0))
def test_dynamic_oracle_is_never_slower_than_the_constant_one_and_stays_in_budget(points, budget_j):
    runs = _pair_runs(points)
    constant, mix = oracle_choice(runs, budget_j), dynamic_oracle_choice(runs, budget_j)
    assert (mix is None) == (constant is None)
    if mix is None:
        return
    assert mix.duration_s <= constant.duration_s + 1e-9
    assert mix.energy_j <= budget_j * (1.0 + 1e-12)
    assert 1 <= len(mix.shares) <= 2 and sum(x for _, x in mix.shares) == pytest.approx(1.0)
    assert all(run.succeeded and 0.0 < x <= 1.0 for run, x in mix.shares)
    assert mix.duration_s == pytest.approx(sum(x * run.duration_s for run, x in mix.shares))
    assert mix.energy_j == pytest.approx(sum(x * run.energy_j for run, x in mix.shares))


@settings(max_examples=40, deadline=None)
@given(points=_RUNS, budget_j=st.floats(50.0, 6000.0))
def test_dynamic_oracle_is_the_lp_optimum(points, budget_j):
    """Checked against PuLP's LP over every successful run (fractions of the path, within budget)."""
    pulp = pytest.importorskip('pulp')
    runs = [run for run in _pair_runs(points) if run.succeeded]
    mix = dynamic_oracle_choice(runs, budget_j)
    problem = pulp.LpProblem('split', pulp.LpMinimize)
    share = [pulp.LpVariable('x%d' % index, lowBound=0.0) for index in range(len(runs))]
    problem += pulp.lpSum(x * run.duration_s for x, run in zip(share, runs))
    problem += pulp.lpSum(share) == 1.0
    problem += pulp.lpSum(x * run.energy_j for x, run in zip(share, runs)) <= budget_j
    status = problem.solve(pulp.PULP_CBC_CMD(msg=False)) if runs else pulp.LpStatusInfeasible
    if mix is None:
        assert status != pulp.LpStatusOptimal
        return
    assert status == pulp.LpStatusOptimal
    assert mix.duration_s == pytest.approx(pulp.value(problem.objective), rel=1e-6)
