"""The price of a task before it is sent: time and energy over a planned path, from PECC's own model.

A fleet manager hands out budgets; it needs to know what a route costs before the task starts. The
estimate uses the model PECC-cal decides with (calibration.RouteEnergyModel: per-pair time per metre
and J/m; calibration.PlanGrowth: the detours replans add), so it is the controller's prediction, not
a second one. During a task in pecc_cal mode the task's learnt model is used (what this route and
this robot have shown so far); otherwise the model's priors (the profile and the route prior).

For a path of d metres (plus the detour metres the model expects on it) it gives:
- EE: the pair the ee mode drives (least profile J/m with RD <= RD_des), its time and energy;
- the fastest RD-feasible pair, its time and energy;
- the Pareto curve of time against energy over the RD-feasible pairs (at most PARETO_POINTS points);
- for a budget E_b: PECC-cal's time and EBU. PECC-cal re-decides as it goes and ends near its budget,
  so over the task it drives a mix of the pairs around the budget: its time is read off the lower
  convex hull of the curve at the energy it may spend, (1 - cal_margin) x E_b, capped at the fastest
  pair's; budget_insufficient when even the least energy exceeds that, with the least budget that
  would do.
"""
import math
from typing import List, Optional, Tuple

import numpy as np

from pecc_ros1.calibration import PlanGrowth, RouteEnergyModel
from pecc_ros1.decide import choose_ee
from pecc_ros1.policy import CalibratedPolicy, Settings
from pecc_ros1.profile import Profile

PARETO_POINTS = 40
SOURCE_TASK = 'task in progress'
SOURCE_PRIOR = 'profile and route prior'


class PairEstimate(object):
    """One pair driven over the whole path: its prediction."""

    __slots__ = ('f_hz', 's_max_mps', 'rd_m', 'time_s', 'energy_j')

    def __init__(self, f_hz, s_max_mps, rd_m, time_s, energy_j):
        self.f_hz = float(f_hz)
        self.s_max_mps = float(s_max_mps)
        self.rd_m = float(rd_m)
        self.time_s = float(time_s)
        self.energy_j = float(energy_j)

    def as_dict(self):
        return {name: getattr(self, name) for name in self.__slots__}


class TaskEstimate(object):
    """What a task over a path will cost (module doc); times in s, energies in J."""

    def __init__(self, plan_length_m, expected_extra_m, rd_des_m, rd_feasible, ee, fastest, pareto, source):
        # type: (float, float, float, bool, PairEstimate, PairEstimate, List[Tuple[float, float]], str) -> None
        self.plan_length_m = float(plan_length_m)
        self.expected_extra_m = float(expected_extra_m)
        self.rd_des_m = float(rd_des_m)
        self.rd_feasible = bool(rd_feasible)
        self.ee = ee
        self.fastest = fastest
        self.pareto = pareto  # (time_s, energy_j), time increasing, energy decreasing
        self.source = source
        self.budget_j = None  # type: Optional[float]
        self.cal_time_s = math.nan
        self.cal_energy_j = math.nan
        self.cal_ebu = math.nan
        self.budget_insufficient = False
        self.least_budget_j = math.nan

    @property
    def least_energy_j(self):
        # type: () -> float
        return self.pareto[-1][1]

    def as_dict(self):
        record = dict(self.__dict__)
        record['ee'] = self.ee.as_dict()
        record['fastest'] = self.fastest.as_dict()
        record['pareto'] = [list(point) for point in self.pareto]
        return record


def route_model(profile, policy=None, power_ratio_prior=1.0):
    # type: (Profile, Optional[object], float) -> Tuple[RouteEnergyModel, PlanGrowth, str]
    """The model of the task in progress when its policy is PECC-cal, else a fresh one (its priors, the
    power ratio the robot's last task measured)."""
    if isinstance(policy, CalibratedPolicy):
        return policy.model, policy.growth, SOURCE_TASK
    model = RouteEnergyModel(profile, prior_distance_m=CalibratedPolicy.PRIOR_DISTANCE_M,
                             prior_time_s=CalibratedPolicy.PRIOR_TIME_S, power_ratio_prior=power_ratio_prior)
    growth = PlanGrowth(CalibratedPolicy.PRIOR_DETOURS, CalibratedPolicy.PRIOR_DETOUR_SPAN_M,
                        CalibratedPolicy.PRIOR_DETOUR_M)
    return model, growth, SOURCE_PRIOR


def pareto_indices(time_s, energy_j, candidates):
    # type: (np.ndarray, np.ndarray, np.ndarray) -> List[int]
    """Candidates no other candidate beats in both time and energy, by increasing time."""
    order = candidates[np.lexsort((energy_j[candidates], time_s[candidates]))]
    front = []  # type: List[int]
    for index in order:
        if not front or energy_j[index] < energy_j[front[-1]]:
            front.append(int(index))
    return front


def thin(points, count):
    # type: (List[Tuple[float, float]], int) -> List[Tuple[float, float]]
    """At most count points, evenly by index, both ends kept."""
    if len(points) <= count:
        return list(points)
    picks = np.unique(np.round(np.linspace(0, len(points) - 1, count)).astype(int))
    return [points[i] for i in picks]


def hull_time_s(pareto, energy_j):
    # type: (List[Tuple[float, float]], float) -> float
    """The least time a mix of the curve's pairs reaches spending energy_j (the lower convex hull,
    linear between its corners); the fastest time when energy_j is more than the fastest pair needs,
    NaN when it is less than the least energy."""
    if energy_j >= pareto[0][1]:
        return pareto[0][0]
    if energy_j < pareto[-1][1]:
        return math.nan
    hull = []  # type: List[Tuple[float, float]]  # by energy increasing: convex in (energy, time)
    for point in sorted(pareto, key=lambda p: p[1]):
        while len(hull) >= 2 and _cross(hull[-2], hull[-1], point) <= 0.0:
            hull.pop()
        hull.append(point)
    for (t0, e0), (t1, e1) in zip(hull[:-1], hull[1:]):
        if e0 <= energy_j <= e1:
            return t0 + (t1 - t0) * (energy_j - e0) / (e1 - e0) if e1 > e0 else min(t0, t1)
    return hull[-1][0]


def _cross(a, b, c):
    """Turn of a -> b -> c in (energy, time): > 0 for a left turn (keeps the lower hull convex)."""
    return (b[1] - a[1]) * (c[0] - a[0]) - (b[0] - a[0]) * (c[1] - a[1])


def estimate_task(profile, settings, plan_length_m, budget_j=None, policy=None, power_ratio_prior=1.0):
    # type: (Profile, Settings, float, Optional[float], Optional[object], float) -> TaskEstimate
    """The estimate of a task over plan_length_m [m] (module doc); policy: the task in progress's;
    power_ratio_prior: the robot's power / its profile's as last measured (TaskController's)."""
    if not (math.isfinite(plan_length_m) and plan_length_m >= 0.0):
        raise ValueError('plan length %r m: must be a finite number >= 0' % (plan_length_m,))
    model, growth, source = route_model(profile, policy, power_ratio_prior)
    time_per_m = model.time_per_m()
    j_per_m = model.j_per_m(time_per_m)
    extra_m = float(growth.expected_extra_m(plan_length_m))
    path_m = plan_length_m + extra_m
    time_s, energy_j = time_per_m * path_m, j_per_m * path_m
    feasible = np.flatnonzero(profile.pair_rd_m <= settings.rd_des_m)
    ee_index = choose_ee(profile, settings.rd_des_m).pair_index
    candidates = feasible if feasible.size else np.array([ee_index])
    front = pareto_indices(time_s, energy_j, candidates)

    def pair(index):
        return PairEstimate(profile.pair_f_hz[index], profile.pair_s_max_mps[index], profile.pair_rd_m[index],
                            time_s[index], energy_j[index])

    result = TaskEstimate(plan_length_m, extra_m, settings.rd_des_m, feasible.size > 0, pair(ee_index),
                          pair(front[0]), thin([(float(time_s[i]), float(energy_j[i])) for i in front],
                                               PARETO_POINTS), source)
    if budget_j is not None:
        price_budget(result, budget_j, settings.cal_margin)
    return result


def price_budget(result, budget_j, cal_margin=0.0):
    # type: (TaskEstimate, float, float) -> TaskEstimate
    """Fill in PECC-cal's time and EBU at budget_j [J] (module doc)."""
    if not (math.isfinite(budget_j) and budget_j > 0.0):
        raise ValueError('budget %r J: must be a finite positive number of joules' % (budget_j,))
    spendable_j = budget_j * (1.0 - cal_margin)
    result.budget_j = float(budget_j)
    result.least_budget_j = result.least_energy_j / (1.0 - cal_margin) if cal_margin < 1.0 else math.inf
    result.budget_insufficient = spendable_j < result.least_energy_j
    if result.budget_insufficient:
        # PECC-cal then drives the least-energy pair and overruns.
        result.cal_time_s, result.cal_energy_j = result.pareto[-1]
    else:
        result.cal_time_s = hull_time_s(result.pareto, spendable_j)
        result.cal_energy_j = min(spendable_j, result.pareto[0][1])
    result.cal_ebu = result.cal_energy_j / budget_j
    return result
