"""Profiling the simulator over an (f, s_max) grid, in-process: the first step of the shipped reference
profile (profile the sim -> train the models -> lookup table).

profile_grid() drives the profiling route once per (f, s_max, seed) at that fixed pair (by default over
the paper's grid, pecc_ros1.pair_grid); mean_by_pair()
averages the runs of each pair (as the paper averages 5 runs per pair); to_profile() turns the averages
into a pecc_ros1.profile.Profile (power_w, rd_m, and avg_speed_mps / latency_mean_s as extra columns).
"""
import collections
import math
from typing import Dict, List, Optional, Sequence, Tuple, Union

from pecc_ros1.pair_grid import PAPER_F_HZ, PAPER_S_MPS
from pecc_ros1.profile import Profile
from pecc_ros1.sim.params import SimParams
from pecc_ros1.sim.routes import Route
from pecc_ros1.sim.run import RunSummary, run_fixed_pair

PAPER_RUNS_PER_PAIR = 5
PROFILING_ROUTE = 'profiling'

AVERAGED_FIELDS = ('duration_s', 'distance_m', 'energy_j', 'power_w', 'latency_mean_s', 'latency_p95_s',
                   'latency_max_s', 'avg_speed_mps', 'speed_p95_mps', 'rd_m', 'released_fraction')

PairKey = Tuple[float, float]


def profile_grid(route=PROFILING_ROUTE, f_list_hz=PAPER_F_HZ, s_list_mps=PAPER_S_MPS,
                 seeds=tuple(range(PAPER_RUNS_PER_PAIR)), params=None):
    # type: (Union[str, Route], Sequence[float], Sequence[float], Sequence[int], Optional[SimParams]) -> List[RunSummary]
    """One fixed-pair run of route per (f, s_max, seed), frequency-major, then speed, then seed."""
    return [run_fixed_pair(route, seed, f_hz, s_max_mps, params=params)
            for f_hz in f_list_hz for s_max_mps in s_list_mps for seed in seeds]


def mean_by_pair(runs):
    # type: (Sequence[RunSummary]) -> Dict[PairKey, Dict[str, float]]
    """{(f_hz, s_max_mps): mean of AVERAGED_FIELDS and of each 'power_<RAIL>_w', plus 'runs' and
    'succeeded' (the share of runs that reached the goal)} over the successful runs of each pair (all
    runs when none succeeded)."""
    grouped = collections.OrderedDict()  # type: Dict[PairKey, List[RunSummary]]
    for run in runs:
        grouped.setdefault((run.f_hz, run.s_max_mps), []).append(run)
    means = collections.OrderedDict()  # type: Dict[PairKey, Dict[str, float]]
    for key, group in grouped.items():
        used = [run for run in group if run.succeeded] or group
        row = dict((name, _mean([getattr(run, name) for run in used])) for name in AVERAGED_FIELDS)
        for rail in used[0].rail_power_w:
            row['power_%s_w' % rail] = _mean([run.rail_power_w[rail] for run in used])
        row['runs'] = float(len(group))
        row['succeeded'] = sum(1.0 for run in group if run.succeeded) / len(group)
        means[key] = row
    return means


def to_profile(runs, source='pecc_ros1.sim profiling'):
    # type: (Sequence[RunSummary], str) -> Profile
    """The F x S Profile of the runs' pair means (the grid must be complete)."""
    means = mean_by_pair(runs)
    f_hz = sorted(set(key[0] for key in means))
    s_mps = sorted(set(key[1] for key in means))
    missing = [(f, s) for f in f_hz for s in s_mps if (f, s) not in means]
    if missing:
        raise ValueError('to_profile: the grid lacks %d pairs, e.g. f_hz=%r s_max_mps=%r'
                         % (len(missing), missing[0][0], missing[0][1]))

    def table(name):
        return [[means[(f, s)][name] for s in s_mps] for f in f_hz]

    extra = {'avg_speed_mps': table('avg_speed_mps'), 'latency_mean_s': table('latency_mean_s')}
    return Profile(f_hz, s_mps, table('power_w'), table('rd_m'), extra=extra, source=source,
                   comments=['simulated AGR profile: %d runs over %d pairs' % (len(runs), len(means))])


def _mean(values):
    # type: (Sequence[float]) -> float
    finite = [value for value in values if not math.isnan(value)]
    return sum(finite) / len(finite) if finite else math.nan
