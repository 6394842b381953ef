"""Profiling the simulator over the paper's grid reproduces the paper's published figures (each within 10%).

Figures (paper, Motivation and Experimental results; /work/shared/REFERENCE.md section 1), all at 1.11 GHz
for the speed sweeps, as the paper reports its latency and RD sweeps at that frequency:
total power +61.67 % from s_max 0.4 to 2.4 (at 1.1136 GHz); +55.87 % from 1.11 to 2.26 GHz at s_max 0.4;
e2e latency 0.36 s -> 1.16 s; RD 0.14 m -> 2.79 m; power at 2.4 below power at 2.0 with average speeds
2.0 and 1.8 m/s; an energy-efficient run: ~27 W, 2.2-3.1 kJ over 80-160 s, and the paper's simulated EE
travel times RS 86.97 s, PT 101.37 s, QU 114.08 s at RD 0.5 m.
"""
import numpy as np
import pytest

from pecc_ros1.pair_grid import PAPER_F_HZ, PAPER_S_MPS
from pecc_ros1.profiling.reference import mean_by_pair, profile_grid
from pecc_ros1.sim.run import run_fixed_pair

F_LOW_HZ, F_HIGH_HZ = PAPER_F_HZ[0], PAPER_F_HZ[-1]
SEEDS = (0, 1, 2)


def within_10_percent(measured, published):
    return abs(measured - published) <= 0.10 * abs(published)


@pytest.fixture(scope='module')
def grid():
    return mean_by_pair(profile_grid(seeds=SEEDS))


@pytest.fixture(scope='module')
def ee_pair():
    """The energy-efficient baseline's pair at RD_des 0.5 m: least P/s_max with rd_m <= 0.5, over a fine grid."""
    speeds = np.round(np.arange(0.40, 2.4001, 0.04), 2)
    means = mean_by_pair(profile_grid(f_list_hz=PAPER_F_HZ[::3], s_list_mps=speeds, seeds=(0,)))
    feasible = [(row['power_w'] / key[1], key) for key, row in means.items() if row['rd_m'] <= 0.5]
    return min(feasible)[1]


def test_every_profiling_run_succeeds(grid):
    assert len(grid) == len(PAPER_F_HZ) * len(PAPER_S_MPS)
    assert all(row['succeeded'] == 1.0 for row in grid.values())


def test_power_grows_61_67_percent_with_speed_at_fixed_frequency(grid):
    increase = grid[(F_LOW_HZ, 2.4)]['power_w'] / grid[(F_LOW_HZ, 0.4)]['power_w'] - 1.0
    assert within_10_percent(100.0 * increase, 61.67)
    for f_hz in PAPER_F_HZ:   # and it grows at every frequency
        assert grid[(f_hz, 2.4)]['power_w'] > 1.2 * grid[(f_hz, 0.4)]['power_w']


def test_power_grows_55_87_percent_with_frequency_at_low_speed(grid):
    increase = grid[(F_HIGH_HZ, 0.4)]['power_w'] / grid[(F_LOW_HZ, 0.4)]['power_w'] - 1.0
    assert within_10_percent(100.0 * increase, 55.87)
    powers = [grid[(f_hz, 0.4)]['power_w'] for f_hz in PAPER_F_HZ]
    assert powers == sorted(powers)


def test_e2e_latency_at_1_11_ghz(grid):
    assert within_10_percent(grid[(F_LOW_HZ, 0.4)]['latency_mean_s'], 0.36)
    assert within_10_percent(grid[(F_LOW_HZ, 2.4)]['latency_mean_s'], 1.16)


def test_reaction_distance_at_1_11_ghz(grid):
    assert within_10_percent(grid[(F_LOW_HZ, 0.4)]['rd_m'], 0.14)
    assert within_10_percent(grid[(F_LOW_HZ, 2.4)]['rd_m'], 2.79)


def test_stop_and_go_at_1_11_ghz_lowers_power_at_the_top_speed(grid):
    at_2_0, at_2_4 = grid[(F_LOW_HZ, 2.0)], grid[(F_LOW_HZ, 2.4)]
    assert at_2_4['power_w'] < at_2_0['power_w']
    assert within_10_percent(at_2_4['avg_speed_mps'], 2.0)
    assert within_10_percent(at_2_0['avg_speed_mps'], 1.8)
    assert at_2_0['released_fraction'] > 0.03 and at_2_4['released_fraction'] > 0.1
    assert grid[(F_HIGH_HZ, 2.4)]['released_fraction'] < 0.02


def test_energy_efficient_runs_match_the_paper(ee_pair):
    f_hz, s_max_mps = ee_pair
    assert f_hz == F_LOW_HZ and 0.7 <= s_max_mps <= 1.0
    published_s = {'RS': 86.97, 'PT': 101.37, 'QU': 114.08}
    powers = []
    for route, travel_s in published_s.items():
        runs = [run_fixed_pair(route, seed, f_hz, s_max_mps) for seed in range(12)]
        assert all(run.succeeded for run in runs)
        durations = [run.duration_s for run in runs]
        energies = [run.energy_j for run in runs]
        assert within_10_percent(np.mean(durations), travel_s)
        assert 0.9 * 80.0 <= min(durations) and max(durations) <= 1.1 * 160.0
        assert 0.9 * 2200.0 <= np.mean(energies) <= 1.1 * 3100.0
        assert np.std(energies) > 100.0   # unknown obstacles make runs of one route differ
        powers.extend(run.power_w for run in runs)
    assert within_10_percent(np.mean(powers), 27.0)
