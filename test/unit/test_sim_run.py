"""Run summaries (their RD by pecc_ros1.run_stats), the sweep-CSV row and in-process profiling."""
import numpy as np
import pytest

from pecc_ros1 import sweep_log
from pecc_ros1.run_stats import weighted_percentile
from pecc_ros1.sim import compute
from pecc_ros1.sim.physics import AgrSim
from pecc_ros1.pair_grid import PAPER_F_HZ, PAPER_S_MPS
from pecc_ros1.profiling.reference import mean_by_pair, profile_grid, to_profile
from pecc_ros1.sim.run import run_fixed_pair, summarize, sweep_row


def test_sim_reaction_distance_is_p95_moving_speed_times_mean_latency():
    sim = AgrSim('RS', 1, f_hz=1.4e9, s_max_mps=1.2, record_cycles=True)
    sim.run()
    summary = summarize(sim)
    speeds, weights = sim.speed_samples()
    assert min(speeds) > 0.05   # only while moving
    assert summary.speed_p95_mps == weighted_percentile(speeds, weights, 95.0)
    assert summary.latency_mean_s == pytest.approx(np.mean([cycle.latency_s for cycle in sim.cycles]))
    assert summary.rd_m == pytest.approx(summary.speed_p95_mps * summary.latency_mean_s)
    assert summary.speed_p95_mps == pytest.approx(1.2, abs=0.03)


def test_run_summary_fields_add_up():
    summary = run_fixed_pair('QU', 2, 1.8e9, 1.4)
    assert summary.succeeded and summary.failure_reason is None
    assert (summary.route, summary.seed, summary.f_hz, summary.s_max_mps) == ('QU', 2, 1.8e9, 1.4)
    assert summary.power_w == pytest.approx(summary.energy_j / summary.duration_s)
    assert sum(summary.rail_power_w.values()) == pytest.approx(summary.power_w)
    assert summary.avg_speed_mps == pytest.approx(summary.distance_m / summary.duration_s)
    assert summary.latency_mean_s <= summary.latency_p95_s <= summary.latency_max_s
    assert set(summary.rail_power_w) == set(compute.RAILS)


def test_sweep_row_has_the_sweep_log_columns():
    summary = run_fixed_pair('PT', 0, 1.5e9, 1.0)
    row = sweep_row(summary, run=3)
    rails = [name for name in row if sweep_log.is_rail_column(name)]
    assert list(row) == list(sweep_log.COLUMNS_BEFORE_RAILS) + rails + list(sweep_log.COLUMNS_AFTER_RAILS)
    assert rails == [sweep_log.rail_column(rail) for rail in compute.RAILS]
    assert row['run'] == 3 and row['route'] == 'PT' and row['succeeded'] == 1
    assert sweep_row(summary)['run'] == summary.seed


def test_profile_grid_and_profile():
    f_list = PAPER_F_HZ[::5]
    runs = profile_grid(f_list_hz=f_list, s_list_mps=PAPER_S_MPS[:3], seeds=(0, 1))
    assert len(runs) == len(f_list) * 3 * 2
    assert [(run.f_hz, run.s_max_mps, run.seed) for run in runs[:3]] == [
        (f_list[0], 0.4, 0), (f_list[0], 0.4, 1), (f_list[0], 0.8, 0)]
    means = mean_by_pair(runs)
    key = (f_list[0], 0.4)
    assert means[key]['power_w'] == pytest.approx(np.mean([run.power_w for run in runs[:2]]))
    assert means[key]['runs'] == 2.0 and means[key]['succeeded'] == 1.0
    assert 'power_MOTORS_w' in means[key]
    profile = to_profile(runs)
    assert profile.power_w.shape == (len(f_list), 3)
    assert profile.lookup(f_list[-1], 0.8)[0] == pytest.approx(means[(f_list[-1], 0.8)]['power_w'])
    assert 'avg_speed_mps' in profile.extra
    with pytest.raises(ValueError, match='lacks'):
        to_profile(runs[:-2])
