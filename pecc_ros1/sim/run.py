"""Whole runs of the simulator and their summaries (the columns of the profiling sweep CSV)."""
import collections
import math
from typing import Dict, Optional, Union

from pecc_ros1.run_stats import percentile, reaction_distance_m, weighted_percentile
from pecc_ros1.sim import compute
from pecc_ros1.sim.params import SimParams
from pecc_ros1.sim.physics import AgrSim
from pecc_ros1.sim.routes import Route

RunSummary = collections.namedtuple('RunSummary', (
    'route seed f_hz s_max_mps duration_s distance_m energy_j power_w rail_power_w latency_mean_s '
    'latency_p95_s latency_max_s avg_speed_mps speed_p95_mps rd_m succeeded failure_reason plan_version '
    'watchdog_releases rearms full_stops released_fraction'))
RunSummary.__doc__ = """What one run did. Units in the names; energy_j and powers are ground truth.

power_w = energy_j / duration_s; rail_power_w: mean power per rail {rail: W}; avg_speed_mps =
distance_m / duration_s; speed_p95_mps: 95th percentile of the speed while moving (time-weighted);
rd_m = speed_p95_mps x latency_mean_s (pecc_ros1.run_stats.reaction_distance_m); plan_version: 1 +
number of replans; watchdog_releases / rearms / full_stops: motor-controller stop-and-go counters;
released_fraction: share of the run the drive was released by the watchdog. f_hz and s_max_mps are
the pair at the end of the run (for a fixed-pair run, the pair)."""

SWEEP_COLUMNS = ('f_hz', 's_max_mps', 'run', 'route', 'duration_s', 'distance_m', 'energy_j', 'power_w')
SWEEP_TAIL_COLUMNS = ('latency_mean_s', 'latency_p95_s', 'latency_max_s', 'avg_speed_mps', 'rd_m', 'succeeded')


def summarize(sim):
    # type: (AgrSim) -> RunSummary
    """The summary of sim's run so far (normally called once sim.done)."""
    duration = sim.time_s
    energy = sim.true_energy_j
    rails = sim.true_rail_energy_j()
    speeds, weights = sim.speed_samples()
    speed_p95 = weighted_percentile(speeds, weights, 95.0) if speeds else 0.0
    latencies = sim.latencies_s
    latency_mean = sum(latencies) / len(latencies) if latencies else math.nan
    per_second = (lambda value: value / duration) if duration > 0.0 else (lambda value: math.nan)
    return RunSummary(
        route=sim.route.name, seed=sim.seed, f_hz=sim.f_hz, s_max_mps=sim.s_max_mps, duration_s=duration,
        distance_m=sim.travelled_m, energy_j=energy, power_w=per_second(energy),
        rail_power_w=dict((rail, per_second(rails[rail])) for rail in compute.RAILS),
        latency_mean_s=latency_mean, latency_p95_s=percentile(latencies, 95.0) if latencies else math.nan,
        latency_max_s=max(latencies) if latencies else math.nan, avg_speed_mps=per_second(sim.travelled_m),
        speed_p95_mps=speed_p95, rd_m=reaction_distance_m(speed_p95, latency_mean),
        succeeded=sim.succeeded, failure_reason=sim.failure_reason, plan_version=sim.plan_version,
        watchdog_releases=sim.watchdog_releases, rearms=sim.rearms, full_stops=sim.full_stops,
        released_fraction=per_second(sim.released_time_s))


def run_fixed_pair(route_name, seed, f_hz, s_max_mps, params=None, obstacle_count=None):
    # type: (Union[str, Route], int, float, float, Optional[SimParams], Optional[int]) -> RunSummary
    """Drive route_name on seed at the fixed pair (f_hz, s_max_mps) to the end; its RunSummary."""
    sim = AgrSim(route_name, seed, params=params, f_hz=f_hz, s_max_mps=s_max_mps,
                 obstacle_count=obstacle_count, record_cycles=False)
    sim.run()
    return summarize(sim)


def sweep_row(summary, run=None):
    # type: (RunSummary, Optional[int]) -> Dict[str, object]
    """The summary as one profiling-sweep CSV row: f_hz, s_max_mps, run, route, duration_s, distance_m,
    energy_j, power_w, power_<RAIL>_w..., latency_mean_s, latency_p95_s, latency_max_s, avg_speed_mps,
    rd_m, succeeded (1/0) (pecc_ros1.sweep_log's columns; run defaults to the seed)."""
    row = collections.OrderedDict()
    values = summary._asdict()
    for column in SWEEP_COLUMNS:
        row[column] = (summary.seed if run is None else run) if column == 'run' else values[column]
    for rail in compute.RAILS:
        row['power_%s_w' % rail] = summary.rail_power_w[rail]
    for column in SWEEP_TAIL_COLUMNS:
        row[column] = values[column]
    row['succeeded'] = int(summary.succeeded)
    return row
