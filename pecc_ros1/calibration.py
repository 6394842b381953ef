"""How far the profile's per-metre energy is from what the rails measure, learnt during a task.

Two estimators, both fed only with what pecc_node has at each control tick (time, distance driven,
metered energy, the pair in force):

PerMetreCalibration - one ratio for every pair: k = measured energy / predicted energy over the metres
    driven since the task started, where the predicted energy sums, for each stretch, the profile's
    P^e/s_max of the pair in use times the metres driven with it. The node's forecast of the energy at
    arrival uses it. Until MIN_DISTANCE_M have been driven, k stays at 1 (too little data).

RouteEnergyModel - per-pair J/m for the rest of the task (PECC-cal). One ratio cannot serve every pair:
    the profile is measured on a profiling route, and on a real route corners, obstacles and replans cost
    a fast speed cap much more time per metre than a slow one (a slow robot is rarely slowed further).
    So the model splits J/m = power x time per metre and learns each part separately:

    - time per metre as a function of the speed cap, from the speeds the robot drove so far. Each tick
      interval k (distance d_k, time t_k, mean speed v_k under cap s_k) tells what a cap s would have
      taken there: d_k / s if s <= v_k (the robot was at least that fast, so s is what would bind);
      t_k if v_k < s and the route held the robot below its cap (v_k < (1 - LIMITED_TOLERANCE) s_k:
      a corner, an obstacle, a start; a higher cap would not have helped); and, when v_k < s with the
      robot at its cap, d_k / min(s, v_k x v_p(s) / v_p(s_k)), where v_p is the profile's speed curve
      (a faster cap gains what it gained while profiling). tau(s) = sum of these / metres driven,
      blended with the profile's own tau over PRIOR_DISTANCE_M so a few metres do not decide alone;
    - power: the profile's power of each pair times k_P = measured energy / the profile's power of the
      pairs in force x their time (blended with power_ratio_prior over PRIOR_TIME_S: 1, or the ratio the
      robot's last task measured, which pecc_node carries from task to task).

    J/m of pair (f, s) = k_P x P^e(f, s) x tau(s) x (the profile's time per metre of (f, s) / the best
    one at the same cap: what stop-and-go at a low f costs, kept from the profile).

    Time per metre in the profile is 1 / avg_speed_mps when it has that column, else 1 / s_max.

PlanGrowth - how often and by how much replans lengthen the path (detours), for PECC-cal's reserve.

PerMetreSpread - how much the measured J/m varies from stretch to stretch of the route, for PECC-cal's
    chance constraint (CalibratedPolicy.CHANCE_ALPHA).
"""
import math
from typing import List, Optional

import numpy as np

from pecc_ros1.profile import Profile

MIN_DISTANCE_M = 5.0
RATIO_LIMITS = (0.5, 3.0)

AVG_SPEED_COLUMN = 'avg_speed_mps'
LIMITED_TOLERANCE = 0.05   # slower than (1 - this) x cap: the route, not the cap, set the speed
PRIOR_DISTANCE_M = 5.0     # the profile's time per metre counts as this many metres driven
# The profile's power counts as this many seconds measured. Short: a robot that draws 20 % more than its
# profile must be believed within a few seconds, or its first decisions spend as if it were the profiled one.
PRIOR_TIME_S = 0.25
STARTUP_MAX_M = 3.0        # the start (first latency, speed ramp) is not learnt from, up to this far
POWER_RATIO_LIMITS = (0.5, 2.0)
CARRY_MIN_TIME_S = 10.0    # a power ratio measured over less is not carried to the next task


class PerMetreCalibration(object):
    def __init__(self, min_distance_m=MIN_DISTANCE_M, ratio_limits=RATIO_LIMITS):
        self.min_distance_m = float(min_distance_m)
        self.ratio_limits = ratio_limits
        self.ratio = 1.0
        self._start_energy_j = None  # type: Optional[float]
        self._start_m = 0.0
        self._last_m = 0.0
        self._predicted_j = 0.0

    @property
    def started(self):
        # type: () -> bool
        return self._start_energy_j is not None

    def start(self, energy_j, travelled_m):
        # type: (float, float) -> None
        self.ratio = 1.0
        self._start_energy_j = float(energy_j)
        self._start_m = self._last_m = float(travelled_m)
        self._predicted_j = 0.0

    def advance(self, energy_j, travelled_m, raw_j_per_m):
        # type: (float, float, Optional[float]) -> float
        """Account the metres since the last call, driven with a pair predicted at raw_j_per_m.

        raw_j_per_m None (no pair applied yet) counts the metres without a prediction: they are left out
        of both sides of the ratio by moving the reference forward.
        """
        start_energy_j = self._start_energy_j
        if start_energy_j is None:
            self.start(energy_j, travelled_m)
            return self.ratio
        driven_m = max(0.0, travelled_m - self._last_m)
        self._last_m = float(travelled_m)
        if raw_j_per_m is None:
            return self.ratio
        self._predicted_j += raw_j_per_m * driven_m
        if travelled_m - self._start_m >= self.min_distance_m and self._predicted_j > 0.0:
            low, high = self.ratio_limits
            measured_j = energy_j - start_energy_j
            self.ratio = min(high, max(low, measured_j / self._predicted_j))
        return self.ratio


def profile_time_per_m(profile):
    # type: (Profile) -> np.ndarray
    """The profile's time per metre of every pair [s/m]: 1 / avg_speed_mps, else 1 / s_max."""
    speed = profile.extra.get(AVG_SPEED_COLUMN)
    cap = profile.pair_s_max_mps
    if speed is None:
        return 1.0 / cap
    speed = np.asarray(speed, dtype=float).ravel()
    # A pair that never moved while profiling gets no usable speed: fall back to its cap.
    return 1.0 / np.where(np.isfinite(speed) & (speed > 0.0), speed, cap)


class RouteEnergyModel(object):
    """Per-pair J/m for the rest of a task from the speeds and energy measured so far (module doc)."""

    def __init__(self, profile, limited_tolerance=LIMITED_TOLERANCE, prior_distance_m=PRIOR_DISTANCE_M,
                 prior_time_s=PRIOR_TIME_S, power_ratio_prior=1.0):
        self.profile = profile
        self.limited_tolerance = float(limited_tolerance)
        self.prior_distance_m = float(prior_distance_m)
        self.prior_time_s = float(prior_time_s)
        self.power_ratio_prior = _clamp_power_ratio(power_ratio_prior)
        columns = profile.s_max_mps.size
        tau = profile_time_per_m(profile).reshape(-1, columns)
        self._best_tau_by_cap = tau.min(axis=0)                       # per cap column [s/m]
        self._pair_column = np.tile(np.arange(columns), profile.f_hz.size)
        self._stop_and_go = (tau / self._best_tau_by_cap[None, :]).ravel()  # >= 1 per pair
        self._last = None  # type: Optional[tuple]
        self._learning = False  # past the start-up
        self._distance_m = []  # type: List[float]
        self._time_s = []  # type: List[float]
        self._column = []  # type: List[int]
        self.measured_j = 0.0
        self.predicted_power_j = 0.0   # the profile's power of the pairs in force x their time

    # ------------------------------------------------------------------ input
    def observe(self, now_s, travelled_m, energy_j, pair_index):
        # type: (float, float, float, Optional[int]) -> None
        """The state at a tick; the interval since the previous tick was driven with pair_index (None:
        no pair in force yet, the interval is not learnt from)."""
        last = self._last
        self._last = (float(now_s), float(travelled_m), float(energy_j))
        if last is None or pair_index is None:
            return
        dt_s = self._last[0] - last[0]
        if not dt_s > 0.0:
            return
        driven_m = max(0.0, self._last[1] - last[1])
        if not self._learning:
            # The standing start is a one-off cost already paid, not what a metre of the route costs:
            # learning begins once the robot first drives at its cap (or has gone STARTUP_MAX_M).
            cap_mps = float(self.profile.pair_s_max_mps[pair_index])
            self._learning = (driven_m / dt_s >= (1.0 - self.limited_tolerance) * cap_mps
                              or self._last[1] >= STARTUP_MAX_M)
            if not self._learning:
                return
        self._distance_m.append(driven_m)
        self._time_s.append(dt_s)
        self._column.append(int(self._pair_column[pair_index]))
        self.measured_j += self._last[2] - last[2]
        self.predicted_power_j += float(self.profile.pair_power_w[pair_index]) * dt_s

    @property
    def distance_m(self):
        # type: () -> float
        return float(sum(self._distance_m))

    # ------------------------------------------------------------------ estimates
    def power_ratio(self):
        # type: () -> float
        """k_P: measured energy / the profile's power x time, blended with power_ratio_prior over
        prior_time_s."""
        seconds = float(sum(self._time_s))
        if seconds <= 0.0 or self.predicted_power_j <= 0.0:
            return self.power_ratio_prior
        mean_power_w = self.predicted_power_j / seconds
        prior_j = self.prior_time_s * mean_power_w
        ratio = (self.measured_j + self.power_ratio_prior * prior_j) / (self.predicted_power_j + prior_j)
        return _clamp_power_ratio(ratio)

    @property
    def learnt_s(self):
        # type: () -> float
        """The seconds of the task learnt from so far (past the start-up)."""
        return float(sum(self._time_s))

    def measured_power_ratio(self):
        # type: () -> Optional[float]
        """k_P from the measurements alone, for the robot's next task; None below CARRY_MIN_TIME_S learnt."""
        if self.learnt_s < CARRY_MIN_TIME_S or self.predicted_power_j <= 0.0:
            return None
        return _clamp_power_ratio(self.measured_j / self.predicted_power_j)

    def time_per_m_by_cap(self):
        # type: () -> np.ndarray
        """tau(s) [s/m] for every cap column of the profile (module doc)."""
        prior = self._best_tau_by_cap
        if not self._time_s:
            return prior.copy()
        caps = self.profile.s_max_mps[None, :]                    # candidate caps s, 1 x S
        d = np.asarray(self._distance_m)[:, None]                 # K x 1
        t = np.asarray(self._time_s)[:, None]
        used = np.asarray(self._column)
        cap_used = self.profile.s_max_mps[used][:, None]
        v = d / t
        limited = v < (1.0 - self.limited_tolerance) * cap_used
        # Speed a faster cap would have reached where the cap held the robot: the profile's speed gain.
        gain = (prior[used][:, None] / prior[None, :])            # v_p(s) / v_p(s_k)
        free_speed = np.minimum(caps, np.maximum(v * gain, 1e-6))
        with np.errstate(divide='ignore', invalid='ignore'):
            time_s = np.where(caps <= v, d / caps, np.where(limited, t, d / free_speed))
        total_m = float(d.sum())
        return (time_s.sum(axis=0) + self.prior_distance_m * prior) / (total_m + self.prior_distance_m)

    def time_per_m(self):
        # type: () -> np.ndarray
        """Predicted s/m of every pair (flat pair order) for the rest of the task."""
        return self.time_per_m_by_cap()[self._pair_column] * self._stop_and_go

    def j_per_m(self, time_per_m=None):
        # type: (Optional[np.ndarray]) -> np.ndarray
        """Predicted J/m of every pair (flat pair order) for the rest of the task."""
        tau = self.time_per_m() if time_per_m is None else time_per_m
        return self.power_ratio() * self.profile.pair_power_w * tau


def _clamp_power_ratio(ratio):
    # type: (float) -> float
    low, high = POWER_RATIO_LIMITS
    return float(min(high, max(low, float(ratio)))) if math.isfinite(ratio) else 1.0


# Replans that lengthen the path (obstacles the map did not have): what to expect before any is seen.
# The rate is 1 per 60 m, held with the weight of 240 m driven: a route's detours come from the few
# obstacles on it, so one met early says little about the rest of the task (class doc).
PRIOR_DETOURS = 4.0          # this many detours ...
PRIOR_DETOUR_SPAN_M = 240.0  # ... per this many metres driven
PRIOR_DETOUR_M = 6.0         # extra metres per detour, counted as one detour seen
DETOUR_MIN_M = 1.0           # a replan this much longer is a detour; shorter growth is counted as such


class PlanGrowth(object):
    """How much longer than planned the path turns out: replans around obstacles the map did not have
    lengthen it, and the rest of the task will likely meet more of them.

    The path's length is travelled + d_r. A jump of it by more than DETOUR_MIN_M between two ticks is a
    detour; smaller growth is added up as it comes. Detours are taken as a Poisson process along the
    path: rate lambda = (detours seen + PRIOR_DETOURS) / (metres driven + PRIOR_DETOUR_SPAN_M), extra
    length per detour D = (their growth + PRIOR_DETOUR_M) / (detours seen + 1). Then for the d_r still
    to drive:

        expected extra metres = (lambda x D + small growth per metre driven) x d_r
        tail reserve metres   = z x D x sqrt(lambda x d_r)        (about z standard deviations)

    Only growth counts: a shorter replan does not make later obstacles less likely.

    The prior's weight (PRIOR_DETOUR_SPAN_M) matters as much as its rate: with a weak prior one detour
    met in the first metres multiplies lambda, and with it the reserve, for the whole task; the robot
    then drives the cheapest pair long after the route has shown no more detours.
    """

    def __init__(self, prior_detours=PRIOR_DETOURS, prior_span_m=PRIOR_DETOUR_SPAN_M, prior_detour_m=PRIOR_DETOUR_M,
                 detour_min_m=DETOUR_MIN_M):
        self.prior_detours = float(prior_detours)
        self.prior_span_m = float(prior_span_m)
        self.prior_detour_m = float(prior_detour_m)
        self.detour_min_m = float(detour_min_m)
        self.length_m = None  # type: Optional[float]  # travelled + d_r at the last tick
        self.travelled_m = 0.0
        self.detours = 0
        self.detour_growth_m = 0.0
        self.small_growth_m = 0.0

    def observe(self, travelled_m, remaining_distance_m):
        # type: (float, Optional[float]) -> None
        if remaining_distance_m is None or not np.isfinite(remaining_distance_m):
            return
        self.travelled_m = max(self.travelled_m, float(travelled_m))
        length_m = self.travelled_m + float(remaining_distance_m)
        if self.length_m is not None:
            growth_m = length_m - self.length_m
            if growth_m > self.detour_min_m:
                self.detours += 1
                self.detour_growth_m += growth_m
            elif growth_m > 0.0:
                self.small_growth_m += growth_m
        self.length_m = length_m if self.length_m is None else max(self.length_m, length_m)

    def detour_rate_per_m(self):
        # type: () -> float
        return (self.detours + self.prior_detours) / (self.travelled_m + self.prior_span_m)

    def detour_length_m(self):
        # type: () -> float
        return (self.detour_growth_m + self.prior_detour_m) / (self.detours + 1.0)

    def expected_extra_m(self, remaining_m):
        # type: (float) -> float
        small_rate = self.small_growth_m / max(self.travelled_m, self.prior_span_m)
        return (self.detour_rate_per_m() * self.detour_length_m() + small_rate) * remaining_m

    def detour_spread_m(self, remaining_m):
        # type: (float) -> float
        """One standard deviation of the detour metres still to come on remaining_m (about)."""
        return float(self.detour_length_m() * np.sqrt(self.detour_rate_per_m() * max(remaining_m, 0.0)))

    def tail_reserve_m(self, remaining_m, z):
        # type: (float, float) -> float
        return z * self.detour_spread_m(remaining_m)


SPREAD_CHUNK_M = 5.0        # the per-metre energy's spread is measured over stretches this long
PRIOR_SPREAD = 0.05         # relative spread assumed before any stretch was measured ...
PRIOR_SPREAD_CHUNKS = 4.0   # ... held with the weight of this many stretches


class PerMetreSpread(object):
    """How much the per-metre energy varies along the route: the relative standard deviation s of
    measured / predicted J/m over stretches of SPREAD_CHUNK_M, predicted with the profile's raw J/m of
    the pair in force (so stretches driven with different pairs compare). The energy still to spend on r
    metres, priced from the mean of n stretches, is then off by about s x r x sqrt(1/n + chunk/r) (the
    mean's error and the rest's own fluctuation), in metres of the pair's J/m.
    """

    def __init__(self, profile, chunk_m=SPREAD_CHUNK_M, prior_spread=PRIOR_SPREAD, prior_chunks=PRIOR_SPREAD_CHUNKS):
        self.raw_j_per_m = profile.pair_power_w * profile_time_per_m(profile)
        self.chunk_m = float(chunk_m)
        self.prior_spread = float(prior_spread)
        self.prior_chunks = float(prior_chunks)
        self.ratios = []  # type: List[float]
        self._last = None  # type: Optional[tuple]
        self._chunk = [0.0, 0.0, 0.0]  # metres, measured J, predicted J of the stretch being measured

    def observe(self, travelled_m, energy_j, pair_index):
        # type: (float, float, Optional[int]) -> None
        last = self._last
        self._last = (float(travelled_m), float(energy_j))
        if last is None or pair_index is None:
            return
        driven_m = max(0.0, self._last[0] - last[0])
        chunk = self._chunk
        chunk[0] += driven_m
        chunk[1] += self._last[1] - last[1]
        chunk[2] += float(self.raw_j_per_m[pair_index]) * driven_m
        if chunk[0] >= self.chunk_m and chunk[2] > 0.0:
            self.ratios.append(chunk[1] / chunk[2])
            self._chunk = [0.0, 0.0, 0.0]

    def relative_spread(self):
        # type: () -> float
        """s: the stretches' relative standard deviation, blended with prior_spread (its variance counts
        as prior_chunks stretches)."""
        n = len(self.ratios)
        variance_sum = self.prior_chunks * self.prior_spread ** 2
        if n >= 2:
            ratios = np.asarray(self.ratios)
            variance_sum += float(((ratios / ratios.mean() - 1.0) ** 2).sum())
        return math.sqrt(variance_sum / (self.prior_chunks + max(n - 1, 0)))

    def energy_spread_m(self, remaining_m):
        # type: (float) -> float
        """One standard deviation of the energy still to spend on remaining_m, in metres (class doc)."""
        if remaining_m <= 0.0:
            return 0.0
        chunks = len(self.ratios) + self.prior_chunks
        return self.relative_spread() * remaining_m * math.sqrt(1.0 / chunks + self.chunk_m / remaining_m)


def normal_quantile(p):
    # type: (float) -> float
    """z with P(N(0, 1) <= z) = p, for 0 < p < 1 (bisection on erf: no scipy in the node's stack)."""
    if not 0.0 < p < 1.0:
        raise ValueError('normal_quantile: p must be in (0, 1), got %r' % (p,))
    low, high = -10.0, 10.0
    for _ in range(80):
        middle = 0.5 * (low + high)
        if 0.5 * (1.0 + math.erf(middle / math.sqrt(2.0))) < p:
            low = middle
        else:
            high = middle
    return 0.5 * (low + high)
