"""Run metrics, one definition for every source of runs: weighted percentiles and the reaction distance.

The simulator's run summaries (pecc_ros1.sim.run) and the robot sweep's run records
(pecc_ros1.profiling.recorder.RunRecorder, fed by pecc_ros1.ros.tools.sweep_backend) both compute their latency
percentiles and RD here, so sim rows and robot rows of a sweep log mean the same.
"""
import math
from typing import Sequence


def weighted_percentile(values, weights, percent):
    # type: (Sequence[float], Sequence[float], float) -> float
    """The smallest value v with at least percent % of the total weight on values <= v (nan if empty)."""
    pairs = sorted(zip(values, weights))
    total = sum(weight for _value, weight in pairs)
    if not pairs or total <= 0.0:
        return math.nan
    threshold = total * percent / 100.0
    running = 0.0
    for value, weight in pairs:
        running += weight
        if running >= threshold - 1e-12 * total:
            return value
    return pairs[-1][0]


def percentile(values, percent):
    # type: (Sequence[float], float) -> float
    """Unweighted percentile by the same rule (nan if empty)."""
    return weighted_percentile(values, [1.0] * len(values), percent)


def reaction_distance_m(speed_p95_mps, latency_mean_s):
    # type: (float, float) -> float
    """A run's reaction distance RD [m] (paper, Observation 3: RD = speed x e2e latency).

    rd_m = (95th percentile of the robot's speed over the run while moving, time-weighted)
           x (mean e2e latency of the run's planning cycles).

    The 95th percentile stands for "the speed the robot drives at" without the start and stop ramps,
    and the mean latency for the time the robot drives blind between two commands. At (1.11 GHz,
    s_max 2.4 m/s): ~2.4 m/s x 1.16 s = 2.79 m, the paper's figure.
    """
    return speed_p95_mps * latency_mean_s
