"""The hindsight oracle: the fastest constant (f, s_max) whose energy on that very run stayed in budget.

Candidates are the RD-feasible pairs of the profile (RD^e <= RD_des) that no other RD-feasible pair
beats on both predicted time and predicted energy (the Pareto set): a pair beaten on both could never
be the fastest pair within a budget, whatever the budget, if the predictions ranked pairs as the runs
do; the runs then say which candidate really was the fastest within budget.

Predictions per metre: time = 1 / avg_speed_mps when the profile has that column (the average speed
measured while profiling, stop-and-go and corners included), else 1 / s_max; energy = power_w x time
(so P^e / s_max without the column, the paper's estimate).

Each candidate is simulated once per (route, RD_des, seed) at that constant pair, and the result is
shared by every budget of the setup: oracle_choice() then only filters by budget. A budget is feasible
on a run when some candidate reached the goal within it.

The dynamic oracle (dynamic_oracle_choice) is the physical limit for the same candidates: it may change
its pair along the path. Of the driven path it drives a fraction x_p at pair p, sum x_p = 1, with
sum x_p E_p <= E_b, and minimises sum x_p T_p, where E_p and T_p are pair p's run on that very seed:
its J/m and s/m times the path it drove (so a constant pair is the vertex x_p = 1, exactly the constant
oracle's run). The optimum of this LP mixes at most two pairs, adjacent on the lower convex hull of the
points (E_p, T_p); it is solved exactly, without an LP solver.
"""
import collections
from typing import Iterable, List, Optional, Sequence

import numpy as np

from pecc_ros1.evaluation.backend import PairRun, SimBackend
from pecc_ros1.profile import Profile

AVG_SPEED_COLUMN = 'avg_speed_mps'


def predicted_time_per_m(profile):
    # type: (Profile) -> np.ndarray
    """Predicted s/m of every pair (flat pair order)."""
    speed = profile.extra.get(AVG_SPEED_COLUMN)
    if speed is None:
        return 1.0 / profile.pair_s_max_mps
    speed = np.asarray(speed, dtype=float).ravel()
    # A non-positive measured speed (a pair that never moved) is never a candidate: infinite time.
    with np.errstate(divide='ignore'):
        return np.where(speed > 0.0, 1.0 / np.where(speed > 0.0, speed, 1.0), np.inf)


def predicted_energy_per_m(profile):
    # type: (Profile) -> np.ndarray
    """Predicted J/m of every pair: power x predicted time per metre."""
    return profile.pair_power_w * predicted_time_per_m(profile)


def pareto_indices(time_per_m, energy_per_m, candidates):
    # type: (np.ndarray, np.ndarray, Iterable[int]) -> List[int]
    """The candidates no other candidate beats on both (<= on both, < on one), by increasing time.

    Of candidates with the very same (time, energy), the first index is kept (one run suffices).
    """
    candidates = [int(i) for i in candidates if np.isfinite(time_per_m[i]) and np.isfinite(energy_per_m[i])]
    # Sweep by time (then energy): a candidate is on the front iff its energy is below every earlier one.
    ordered = sorted(candidates, key=lambda i: (time_per_m[i], energy_per_m[i], i))
    front = []  # type: List[int]
    best_energy = np.inf
    for index in ordered:
        if energy_per_m[index] < best_energy:
            front.append(index)
            best_energy = energy_per_m[index]
    return front


def candidate_pairs(profile, rd_des_m):
    # type: (Profile, float) -> List[int]
    """Pair indices the oracle simulates for RD_des: the RD-feasible Pareto set (maybe empty)."""
    feasible = np.flatnonzero(profile.pair_rd_m <= rd_des_m)
    return pareto_indices(predicted_time_per_m(profile), predicted_energy_per_m(profile), feasible)


def simulate_candidates(backend, route, seed, profile, rd_des_m):
    # type: (SimBackend, str, int, Profile, float) -> List[PairRun]
    """Every candidate pair driven once on (route, seed)."""
    return [backend.run_pair(route, seed, float(profile.pair_f_hz[i]), float(profile.pair_s_max_mps[i]))
            for i in candidate_pairs(profile, rd_des_m)]


def oracle_choice(runs, budget_j):
    # type: (Sequence[PairRun], float) -> Optional[PairRun]
    """The fastest successful run with energy <= budget_j (ties: less energy); None: infeasible budget."""
    within = [run for run in runs if run.succeeded and run.energy_j <= budget_j]
    if not within:
        return None
    return min(within, key=lambda run: (run.duration_s, run.energy_j))


PairMix = collections.namedtuple('PairMix', 'duration_s energy_j shares')
PairMix.__doc__ = """The dynamic oracle's split of the path: travel time [s], energy [J], and shares, one or two
(PairRun, fraction of the path) whose fractions sum to 1."""


def dynamic_oracle_choice(runs, budget_j):
    # type: (Sequence[PairRun], float) -> Optional[PairMix]
    """The fastest split of the path over the successful runs within budget_j (module doc); None when no
    run fits (the same runs as oracle_choice's None). An ample budget gives the fastest run alone."""
    fastest = oracle_choice(runs, float('inf'))
    if oracle_choice(runs, budget_j) is None or fastest is None:
        return None
    if fastest.energy_j <= budget_j:
        return PairMix(fastest.duration_s, fastest.energy_j, ((fastest, 1.0),))
    hull = _lower_hull([run for run in runs if run.succeeded and run.energy_j < fastest.energy_j] + [fastest])
    # hull runs from the cheapest run to the fastest; the budget lies between two adjacent vertices.
    above = next(index for index, run in enumerate(hull) if run.energy_j > budget_j)
    cheap, dear = hull[above - 1], hull[above]
    weight = (budget_j - cheap.energy_j) / (dear.energy_j - cheap.energy_j)
    duration_s = cheap.duration_s + weight * (dear.duration_s - cheap.duration_s)
    energy_j = cheap.energy_j + weight * (dear.energy_j - cheap.energy_j)
    shares = tuple(share for share in ((cheap, 1.0 - weight), (dear, weight)) if share[1] > 0.0)
    return PairMix(duration_s, energy_j, shares)


def _lower_hull(runs):
    # type: (Sequence[PairRun]) -> List[PairRun]
    """The lower convex hull of the points (energy, time), by increasing energy (Andrew's monotone chain)."""
    hull = []  # type: List[PairRun]
    for run in sorted(runs, key=lambda r: (r.energy_j, r.duration_s)):
        while len(hull) >= 2 and _cross(hull[-2], hull[-1], run) <= 0.0:
            hull.pop()
        hull.append(run)
    return hull


def _cross(origin, a, b):
    # type: (PairRun, PairRun, PairRun) -> float
    """> 0 when origin -> a -> b turns left in the (energy, time) plane."""
    return ((a.energy_j - origin.energy_j) * (b.duration_s - origin.duration_s)
            - (a.duration_s - origin.duration_s) * (b.energy_j - origin.energy_j))
