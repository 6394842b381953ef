"""The hindsight oracle: RD-feasible Pareto candidates and the fastest run within budget."""
import numpy as np

from pecc_ros1.evaluation.backend import PairRun
from pecc_ros1.evaluation.oracle import (candidate_pairs, oracle_choice, pareto_indices, predicted_energy_per_m,
                                         predicted_time_per_m, simulate_candidates)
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
