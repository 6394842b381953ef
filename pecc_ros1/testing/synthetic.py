"""A smooth synthetic robot for tests and demos: sweep runs shaped after the paper's published figures.

Not a model of any real robot. At 1.11 GHz and s_max 0.4 m/s the total power is 17 W; it rises by
55.87 % from 1.11 to 2.26 GHz and by 61.67 % from s_max 0.4 to 2.4 m/s (multiplicatively); the maximum
e2e latency rises from 0.36 s to 1.16 s over s_max at 1.11 GHz and falls with f; the reaction distance is
avg_speed x max latency (0.14 m at 1.11 GHz, 0.4 m/s). Each run adds multiplicative Gaussian noise;
failed runs (succeeded 0) report 3x the power.
"""
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from pecc_ros1.pair_grid import PAPER_F_HZ, PAPER_S_MPS
from pecc_ros1.sweep_log import rail_column

ROUTE_DISTANCE_M = 20.0


def _speed_fraction(s_max_mps):
    return (np.asarray(s_max_mps, float) - 0.4) / 2.0


def power_w(f_hz, s_max_mps):
    # type: (Any, Any) -> np.ndarray
    f_fraction = (np.asarray(f_hz, float) / 1e9 - 1.1136) / (2.2656 - 1.1136)
    return 17.0 * (1.0 + 0.5587 * f_fraction) * (1.0 + 0.6167 * _speed_fraction(s_max_mps))


def latency_max_s(f_hz, s_max_mps):
    # type: (Any, Any) -> np.ndarray
    return 0.36 * (1.1136e9 / np.asarray(f_hz, float)) ** 0.8 * (1.0 + 2.222 * _speed_fraction(s_max_mps) ** 1.5)


def avg_speed_mps(f_hz, s_max_mps):
    # type: (Any, Any) -> np.ndarray
    slow_down = 0.08 * _speed_fraction(s_max_mps) * (1.1136e9 / np.asarray(f_hz, float))
    return np.asarray(s_max_mps, float) * (0.97 - slow_down)


def rd_m(f_hz, s_max_mps):
    # type: (Any, Any) -> np.ndarray
    return avg_speed_mps(f_hz, s_max_mps) * latency_max_s(f_hz, s_max_mps)


def synthetic_runs(f_hz_list=None, s_list_mps=None, runs_per_pair=5, noise=0.02, seed=0,
                   rails=('VDD_IN', 'MOTORS'), failed_fraction=0.0):
    # type: (Optional[Sequence[float]], Optional[Sequence[float]], int, float, int, Sequence[str], float) -> List[Dict[str, Any]]
    """Complete sweep-log records (pecc_ros1.sweep_log columns) for every pair x run."""
    random = np.random.RandomState(seed)
    records = []
    for f_hz in (PAPER_F_HZ if f_hz_list is None else f_hz_list):
        for s_max in (PAPER_S_MPS if s_list_mps is None else s_list_mps):
            for run in range(runs_per_pair):
                records.append(_record(float(f_hz), float(s_max), run, random, noise, rails,
                                       random.uniform() < failed_fraction))
    return records


def _record(f_hz, s_max, run, random, noise, rails, failed):
    def noisy(value):
        return float(value) * (1.0 + noise * random.standard_normal())

    # A failed run (stuck, aborted) measures nonsense: training must leave it out.
    garbage = 3.0 if failed else 1.0
    power = garbage * noisy(power_w(f_hz, s_max))
    speed = noisy(avg_speed_mps(f_hz, s_max))
    latency_max = noisy(latency_max_s(f_hz, s_max))
    duration = ROUTE_DISTANCE_M / speed
    record = {
        'f_hz': f_hz, 's_max_mps': s_max, 'run': run, 'route': 'SYN',
        'duration_s': duration, 'distance_m': ROUTE_DISTANCE_M, 'energy_j': power * duration, 'power_w': power,
        'latency_mean_s': 0.6 * latency_max, 'latency_p95_s': 0.85 * latency_max, 'latency_max_s': latency_max,
        'avg_speed_mps': speed, 'rd_m': speed * latency_max, 'succeeded': not failed,
    }
    shares = np.linspace(1.0, 2.0, len(rails))
    for rail, share in zip(rails, shares / shares.sum()):
        record[rail_column(rail)] = power * float(share)
    return record
