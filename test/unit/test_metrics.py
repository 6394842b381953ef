"""Run metrics shared by the simulator and the robot sweep: percentiles and the reaction distance."""
import math

import pytest

from pecc_ros1.run_stats import percentile, reaction_distance_m, weighted_percentile


def test_weighted_percentile():
    assert weighted_percentile([1.0, 2.0, 3.0], [1.0, 1.0, 1.0], 50.0) == 2.0
    assert weighted_percentile([3.0, 1.0], [1.0, 99.0], 95.0) == 1.0
    assert weighted_percentile([3.0, 1.0], [10.0, 90.0], 95.0) == 3.0
    assert percentile([5.0, 1.0, 4.0, 2.0, 3.0], 100.0) == 5.0
    assert math.isnan(weighted_percentile([], [], 95.0))


def test_weighted_percentile_edges():
    assert math.isnan(weighted_percentile([1.0, 2.0], [0.0, 0.0], 50.0))  # no weight: no percentile
    assert percentile([4.0, 2.0], 0.0) == 2.0  # the smallest value
    # 0.1 + 0.2 + 0.7 is not exactly 1.0 in floats; the threshold's tolerance still picks the last value
    assert weighted_percentile([1.0, 2.0, 3.0], [0.1, 0.2, 0.7], 100.0) == 3.0
    assert weighted_percentile([1.0, 2.0, 3.0], [0.1, 0.2, 0.7], 30.0) == 2.0


def test_reaction_distance_is_p95_speed_times_mean_latency():
    assert reaction_distance_m(2.4, 1.16) == pytest.approx(2.784)  # the paper's 1.11 GHz, 2.4 m/s point
    assert reaction_distance_m(0.0, 1.16) == 0.0
