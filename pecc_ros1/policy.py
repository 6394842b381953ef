"""When to decide during a task, and with what per-metre budget: the controller modes.

Every mode sees the same ControlState at each control tick and may return a new Decision:

- off:        never decides (the node only meters and publishes).
- fixed:      the configured pair, once at task start.
- ee:         the energy-efficient pair (least predicted J/m with RD <= RD_des), once at task start.
- pecc0:      PECC-0, once at task start with E_bpm = E_b / d_r.
- pecc_delta: PECC-delta, at start and every delta_s with E_bpm = E_avail / d_r,
              E_avail = E_b - E_consumed.
- pecc_cal:   PECC-delta whose per-metre energy estimates are calibrated online (see CalibratedPolicy).

The node, the simulator runner and the evaluation harness all use these classes (one implementation).
"""
import logging
import math
from typing import List, Optional

import numpy as np

from pecc_ros1 import calibration
from pecc_ros1.calibration import PerMetreSpread, PlanGrowth, RouteEnergyModel
from pecc_ros1.decide import Decision, budget_j_per_m, choose_ee, choose_fixed, choose_pecc
from pecc_ros1.profile import Profile

LOG = logging.getLogger(__name__)

MODES = ('off', 'fixed', 'ee', 'pecc0', 'pecc_delta', 'pecc_cal')


class Settings(object):
    """The controller's tunables (cfg/PECC.cfg), SI units."""

    def __init__(self, mode='pecc0', rd_des_m=0.5, omega=1.0, delta_s=10.0, fixed_f_hz=0.0,
                 fixed_s_max_mps=0.0, cal_hysteresis=0.02, cal_margin=0.0, solver='exact'):
        if mode not in MODES:
            raise ValueError('unknown mode %r; one of %s' % (mode, ', '.join(MODES)))
        self.mode = mode
        self.rd_des_m = float(rd_des_m)
        self.omega = float(omega)
        self.delta_s = float(delta_s)
        self.fixed_f_hz = float(fixed_f_hz)
        self.fixed_s_max_mps = float(fixed_s_max_mps)
        self.cal_hysteresis = float(cal_hysteresis)
        self.cal_margin = float(cal_margin)
        self.solver = solver

    def copy(self, **changes):
        values = dict(self.__dict__)
        values.update(changes)
        return Settings(**values)


class ControlState(object):
    """What a policy sees at a tick."""

    __slots__ = ('now_s', 'budget_j', 'energy_consumed_j', 'remaining_distance_m', 'travelled_m')

    def __init__(self, now_s, budget_j, energy_consumed_j, remaining_distance_m, travelled_m):
        self.now_s = float(now_s)
        self.budget_j = float(budget_j)
        self.energy_consumed_j = float(energy_consumed_j)
        self.remaining_distance_m = remaining_distance_m  # None while no plan or no pose is known
        self.travelled_m = float(travelled_m)

    @property
    def energy_available_j(self):
        # type: () -> float
        return self.budget_j - self.energy_consumed_j

    @property
    def usable(self):
        # type: () -> bool
        """A decision needs a finite d_r and finite energies; otherwise the current pair is held."""
        return (self.remaining_distance_m is not None and math.isfinite(self.remaining_distance_m)
                and math.isfinite(self.budget_j) and math.isfinite(self.energy_consumed_j))


class Policy(object):
    """Base: holds the current decision; subclasses say when and how to decide."""

    name = ''

    def __init__(self, profile, settings):
        # type: (Profile, Settings) -> None
        self.profile = profile
        self.settings = settings
        self.current = None  # type: Optional[Decision]
        self.decisions = []  # type: List[Decision]

    def start(self, state):
        # type: (ControlState) -> Optional[Decision]
        """Called at task start; may be called again while d_r is unknown (no plan yet)."""
        return None

    def update(self, state):
        # type: (ControlState) -> Optional[Decision]
        """Called at every tick after start; returns a new decision or None to hold."""
        if self.current is None:
            return self.start(state)
        return None

    def _accept(self, decision, state):
        # type: (Decision, ControlState) -> Decision
        self.current = decision
        self.decisions.append(decision)
        LOG.debug('%s at %.2f s: %r', self.name, state.now_s, decision)
        return decision


class OffPolicy(Policy):
    name = 'off'

    def update(self, state):
        return None


class FixedPolicy(Policy):
    name = 'fixed'

    def start(self, state):
        f_hz = self.settings.fixed_f_hz or self.profile.f_max_hz
        s_mps = self.settings.fixed_s_max_mps or self.profile.s_max_limit_mps
        return self._accept(choose_fixed(self.profile, f_hz, s_mps, self.settings.rd_des_m), state)


class EnergyEfficientPolicy(Policy):
    name = 'ee'

    def start(self, state):
        return self._accept(choose_ee(self.profile, self.settings.rd_des_m), state)


class Pecc0Policy(Policy):
    """PECC-0: one decision with E_bpm = E_b / d_r, taken as soon as d_r is known."""

    name = 'pecc0'

    def start(self, state):
        if not state.usable:
            return None
        return self._accept(self._choose(state), state)

    def _choose(self, state, j_per_m=None):
        ebpm = budget_j_per_m(state.energy_available_j, state.remaining_distance_m)
        return choose_pecc(self.profile, self.settings.rd_des_m, ebpm, self.settings.omega,
                           self.settings.solver, j_per_m=j_per_m)


class PeccDeltaPolicy(Pecc0Policy):
    """PECC-delta: decide again every delta_s with the energy still available."""

    name = 'pecc_delta'

    def __init__(self, profile, settings):
        Pecc0Policy.__init__(self, profile, settings)
        self._last_decision_s = None  # type: Optional[float]

    def start(self, state):
        decision = Pecc0Policy.start(self, state)
        if decision is not None:
            self._last_decision_s = state.now_s
        return decision

    def update(self, state):
        if self.current is None:
            return self.start(state)
        if state.now_s - self._last_decision_s < self.period_s() or not state.usable:
            return None
        self._last_decision_s = state.now_s
        return self._redecide(state)

    def period_s(self):
        # type: () -> float
        """Seconds between two decisions."""
        return self.settings.delta_s

    def _redecide(self, state):
        # type: (ControlState) -> Optional[Decision]
        decision = self._choose(state)
        if decision.same_pair(self.current):
            self.current = decision  # refreshed predictions, same actuation
            return None
        return self._accept(decision, state)


class CalibratedPolicy(PeccDeltaPolicy):
    """PECC-cal: PECC-delta with per-pair J/m and speeds learnt online, and a reserve for detours.

    The paper's estimate P^e/s_max assumes the robot drives at s_max; turns, obstacles and stop-and-go
    make the real J/m differ, by an amount that depends on the pair (a fast cap loses more to a corner
    than a slow one), and replans around obstacles the map did not have make the path longer than d_r
    said. So, at every tick (pecc_node's control tick; only what the node knows is used):

    - calibration.RouteEnergyModel learns from the time, the distance driven, the metered energy and
      the pair in force the time per metre tau_i and the J/m e_i of every pair on this route (its power
      ratio starts from power_ratio_prior: the one the robot's last task measured, else 1);
    - calibration.PlanGrowth learns how often and by how much replans lengthen the path.

    Every min(delta_s, PERIOD_S), and at once when a replan has made the path longer by more than
    REPLAN_TRIGGER_M, it decides: the planning budget per metre is

        E_bpm = (E_avail + (BUDGET_AIM - cal_margin) x E_b)
                / (d_r + expected detour metres + TAIL_Z x their spread)

    and the pair is the RD-feasible one with the least predicted time per metre tau_i among those with
    e_i x slack <= E_bpm (equal tau: the cheaper, then the higher f) that also leave room to fall back:
    driven for the next FALLBACK_HORIZON_M and then the cheapest pair e_min over d_r x (1 +
    FALLBACK_EXTRA) - FALLBACK_HORIZON_M + the expected detour metres, the energy stays within
    E_avail + BUDGET_AIM x E_b. slack = 1 + MODEL_SLACK x SLACK_SPAN_M / (SLACK_SPAN_M + metres
    learnt) covers the model's error while it has learnt little. When none fits, the one with the least
    e_i. BUDGET_AIM > 0 plans slightly past the budget because the last metres (the slow approach to
    the goal) cost less than the model's J/m; the fallback guards the runs where a late detour would
    leave too little for even the cheapest pair, without holding back where the budget is ample.
    The class constants are tuned with bench/tune_pecc_cal.py (docs/results-pecc-cal.md).

    This is PECC's problem (Eq. 1-7) with its time terms replaced by the learnt travel time: the
    paper's normalised f and s_max terms would also buy CPU frequency that does not make the robot
    faster once RD_des is met. The Decision's objective is tau_i / (fastest RD-feasible tau) - 1 plus
    omega x epsilon; its j_per_m is e_i and its budget_j_per_m the planning E_bpm above (the E_bpm
    of the path expected, for the fastest pair taken as below).

    The tail reserve is not held where it only holds the robot back: the fastest RD-feasible pair is
    taken from the start if it fits E_avail + BUDGET_AIM x E_b over d_r and the expected detours with
    FASTEST_MARGIN to spare (FASTEST_START), and held until a decision first finds it does not; later,
    it is taken whenever it fits that path with ENDGAME_MARGIN to spare (ENDGAME_FASTEST: a reserve kept
    then would go unspent, as no pair spends faster). ENDGAME_M (no tail reserve in the last metres)
    and CHANCE_ALPHA (the reserve as a chance constraint on the detours' and the per-metre energy's
    spread) are off.

    The reserve for detours fades as the goal nears (fewer metres left for obstacles to appear on),
    so the task ends close to its budget. Hysteresis: a new pair replaces the current one only when
    the current one no longer fits E_bpm, or the new one is faster by more than cal_hysteresis (a
    fraction of the fastest pair's time per metre), so the pair does not flap between neighbours.
    """

    name = 'pecc_cal'
    TAIL_Z = 0.8             # reserve for this many standard deviations more detours than expected
    REPLAN_TRIGGER_M = 1.0   # a path this much longer than at the last decision: decide now
    # The priors of the learnt models (calibration.py): what is assumed before the route has shown it.
    PRIOR_DETOURS = calibration.PRIOR_DETOURS
    PRIOR_DETOUR_SPAN_M = calibration.PRIOR_DETOUR_SPAN_M
    PRIOR_DETOUR_M = calibration.PRIOR_DETOUR_M
    PRIOR_DISTANCE_M = calibration.PRIOR_DISTANCE_M
    PRIOR_TIME_S = calibration.PRIOR_TIME_S
    PERIOD_S = 2.5           # decide at least this often, even if delta_s is longer
    BUDGET_AIM = 0.01        # plan to spend this fraction of E_b more than E_b (the last metres cost less)
    MODEL_SLACK = 0.0        # e_i x (1 + this x SLACK_SPAN_M / (SLACK_SPAN_M + metres learnt)) must fit
    SLACK_SPAN_M = 20.0
    FALLBACK_EXTRA = 0.1     # > 0: a pair must also leave room to finish at the cheapest pair on a path
    FALLBACK_HORIZON_M = 10.0  # this fraction longer, from this many metres ahead (_fallback_fits)
    # Fastest-fits start (_fastest_on_the_expected_path): 1 takes the fastest RD-feasible pair from the
    # start wherever it fits the path expected with FASTEST_MARGIN to spare, and holds it while it does;
    # 0: off. The path expected: d_r and FASTEST_DETOURS of the expected detours (no tail reserve).
    FASTEST_START = 1.0
    FASTEST_MARGIN = 0.03
    FASTEST_DETOURS = 1.0
    # The end game: in the last ENDGAME_M metres no tail reserve, and ENDGAME_AIM instead of BUDGET_AIM
    # (0: off); the detours still possible there are few, and the reserve kept would go unspent.
    # ENDGAME_FASTEST 1: the fastest pair whenever it fits the path expected with ENDGAME_MARGIN to spare,
    # at any point of the task (a reserve kept then could not be spent faster than that pair spends it).
    ENDGAME_M = 0.0
    ENDGAME_AIM = 0.01
    ENDGAME_FASTEST = 1.0
    ENDGAME_MARGIN = 0.045
    # A chance constraint instead of TAIL_Z (0: off): reserve z_alpha standard deviations of the detours
    # and of the per-metre energy still to come (calibration.PerMetreSpread), P(N > z_alpha) = alpha.
    CHANCE_ALPHA = 0.0
    TUNABLES = ('TAIL_Z', 'REPLAN_TRIGGER_M', 'PRIOR_DETOURS', 'PRIOR_DETOUR_SPAN_M', 'PRIOR_DETOUR_M',
                'PRIOR_DISTANCE_M', 'PRIOR_TIME_S', 'PERIOD_S', 'BUDGET_AIM', 'MODEL_SLACK', 'SLACK_SPAN_M',
                'FALLBACK_EXTRA', 'FALLBACK_HORIZON_M', 'FASTEST_START', 'FASTEST_MARGIN', 'FASTEST_DETOURS',
                'ENDGAME_M', 'ENDGAME_AIM', 'ENDGAME_FASTEST', 'ENDGAME_MARGIN', 'CHANCE_ALPHA')

    def __init__(self, profile, settings, power_ratio_prior=1.0):
        PeccDeltaPolicy.__init__(self, profile, settings)
        self.model = RouteEnergyModel(profile, prior_distance_m=self.PRIOR_DISTANCE_M, prior_time_s=self.PRIOR_TIME_S,
                                      power_ratio_prior=power_ratio_prior)
        self.growth = PlanGrowth(self.PRIOR_DETOURS, self.PRIOR_DETOUR_SPAN_M, self.PRIOR_DETOUR_M)
        self.spread = PerMetreSpread(profile)
        self._decided_length_m = None  # type: Optional[float]  # travelled + d_r at the last decision
        self._time_per_m = None  # type: Optional[np.ndarray]  # the model's tau_i at the last choice
        self._j_per_m = None  # type: Optional[np.ndarray]  # the model's e_i at the last choice
        self._committed = bool(self.FASTEST_START)  # on the fastest pair by the fastest-fits start

    @property
    def ratio(self):
        # type: () -> float
        """The learnt power ratio k_P (measured / the profile's power of the pairs used)."""
        return self.model.power_ratio()

    def update(self, state):
        # type: (ControlState) -> Optional[Decision]
        self.model.observe(state.now_s, state.travelled_m, state.energy_consumed_j,
                           None if self.current is None else self.current.pair_index)
        self.growth.observe(state.travelled_m, state.remaining_distance_m)
        if self.CHANCE_ALPHA > 0.0:  # the spread's only use
            self.spread.observe(state.travelled_m, state.energy_consumed_j,
                                None if self.current is None else self.current.pair_index)
        if self.current is not None and state.usable and self._path_grew(state):
            self._last_decision_s = state.now_s
            decision = self._redecide(state)
        else:
            decision = PeccDeltaPolicy.update(self, state)
        if state.usable and self._last_decision_s == state.now_s:
            self._decided_length_m = state.travelled_m + state.remaining_distance_m
        return decision

    def period_s(self):
        # type: () -> float
        return min(self.settings.delta_s, self.PERIOD_S)

    def _path_grew(self, state):
        # type: (ControlState) -> bool
        """A replan made the path longer since the last decision (an obstacle the map did not have)."""
        length_m = state.travelled_m + state.remaining_distance_m
        return self._decided_length_m is not None and length_m > self._decided_length_m + self.REPLAN_TRIGGER_M

    def planning_budget_j_per_m(self, state):
        # type: (ControlState) -> float
        """E_bpm over the path still expected, detour reserve included (class doc)."""
        remaining_m = state.remaining_distance_m
        endgame = remaining_m <= self.ENDGAME_M
        available_j = self._available_j(state, self.ENDGAME_AIM if endgame else self.BUDGET_AIM)
        if remaining_m <= 0.0:
            return budget_j_per_m(available_j, remaining_m)
        tail_m = 0.0 if endgame else self.tail_reserve_m(remaining_m)
        return budget_j_per_m(available_j, remaining_m + self.growth.expected_extra_m(remaining_m) + tail_m)

    def tail_reserve_m(self, remaining_m):
        # type: (float) -> float
        """Metres of path held back beyond the expected: TAIL_Z standard deviations of the detours, or,
        with CHANCE_ALPHA, the chance constraint's z_alpha of the detours' and the energy's spread."""
        if not self.CHANCE_ALPHA > 0.0:
            return self.growth.tail_reserve_m(remaining_m, self.TAIL_Z)
        z = calibration.normal_quantile(1.0 - self.CHANCE_ALPHA)
        return z * math.hypot(self.growth.detour_spread_m(remaining_m), self.spread.energy_spread_m(remaining_m))

    def _available_j(self, state, aim):
        # type: (ControlState, float) -> float
        """E_avail + (aim - cal_margin) x E_b: what a plan may spend."""
        return state.energy_available_j + (aim - self.settings.cal_margin) * state.budget_j

    def expected_path_budget_j_per_m(self, state, margin):
        # type: (ControlState, float) -> float
        """E_bpm over the path expected (d_r and FASTEST_DETOURS of the expected detours, no tail
        reserve), margin of it kept to spare: what the fastest-fits start and the end game check."""
        remaining_m = state.remaining_distance_m
        path_m = remaining_m + self.FASTEST_DETOURS * self.growth.expected_extra_m(remaining_m)
        return budget_j_per_m(self._available_j(state, self.BUDGET_AIM), path_m * (1.0 + margin))

    def _fastest_on_the_expected_path(self, state, fastest):
        # type: (ControlState, int) -> Optional[Decision]
        """The fastest pair, if the fastest-fits start still holds it (it has fitted the path expected
        with FASTEST_MARGIN at every decision so far) or the end game takes it (it fits that path with
        ENDGAME_MARGIN now: a reserve kept beyond it could not be spent faster); else None."""
        if not (self._committed or self.ENDGAME_FASTEST):
            return None
        j_per_m = self._j_per_m
        time_per_m = self._time_per_m
        assert j_per_m is not None and time_per_m is not None, 'the pairs are priced first'
        start_bpm = self.expected_path_budget_j_per_m(state, self.FASTEST_MARGIN)
        self._committed = self._committed and bool(j_per_m[fastest] <= max(start_bpm, 0.0))
        if self._committed:
            return self._decision(fastest, start_bpm, float(time_per_m[fastest]))
        end_bpm = self.expected_path_budget_j_per_m(state, self.ENDGAME_MARGIN)
        if self.ENDGAME_FASTEST and j_per_m[fastest] <= max(end_bpm, 0.0):
            return self._decision(fastest, end_bpm, float(time_per_m[fastest]))
        return None

    def _fallback_fits(self, state, per_metre, feasible):
        # type: (ControlState, np.ndarray, np.ndarray) -> np.ndarray
        """Per feasible pair: driven for the next FALLBACK_HORIZON_M, then the cheapest pair for the
        rest, made longer by FALLBACK_EXTRA x d_r beyond the expected detours, stays in budget."""
        remaining_m = state.remaining_distance_m
        if not self.FALLBACK_EXTRA > 0.0 or remaining_m <= 0.0:
            return np.ones(feasible.size, dtype=bool)
        horizon_m = min(remaining_m, self.FALLBACK_HORIZON_M)
        rest_m = remaining_m * (1.0 + self.FALLBACK_EXTRA) - horizon_m + self.growth.expected_extra_m(remaining_m)
        available_j = self._available_j(state, self.BUDGET_AIM)
        cheapest = float(per_metre[feasible].min())
        return per_metre[feasible] * horizon_m + cheapest * rest_m <= available_j

    def _choose(self, state, j_per_m=None):
        time_per_m = self._time_per_m = self.model.time_per_m()
        per_metre = self._j_per_m = self.model.j_per_m(time_per_m)
        ebpm = self.planning_budget_j_per_m(state)
        feasible = np.flatnonzero(self.profile.pair_rd_m <= self.settings.rd_des_m)
        if feasible.size == 0:
            # No pair meets RD_des: PECC's own rule (the smallest-RD pair, flagged rd_feasible False).
            return choose_pecc(self.profile, self.settings.rd_des_m, ebpm, self.settings.omega,
                               self.settings.solver, j_per_m=per_metre)
        fastest = int(feasible[np.lexsort((-self.profile.pair_f_hz[feasible], per_metre[feasible],
                                           time_per_m[feasible]))[0]])
        taken = self._fastest_on_the_expected_path(state, fastest)
        if taken is not None:
            return taken
        slack = 1.0 + self.MODEL_SLACK * self.SLACK_SPAN_M / (self.SLACK_SPAN_M + self.model.distance_m)
        fits = feasible[(per_metre[feasible] * slack <= max(ebpm, 0.0))
                        & self._fallback_fits(state, per_metre * slack, feasible)]
        if fits.size:
            # The fastest pair that fits; equal speed: the cheaper, then the higher f (smaller RD).
            order = np.lexsort((-self.profile.pair_f_hz[fits], per_metre[fits], time_per_m[fits]))
            index = int(fits[order[0]])
        else:
            # Nothing fits: the least energy, then the fastest.
            order = np.lexsort((time_per_m[feasible], per_metre[feasible]))
            index = int(feasible[order[0]])
        return self._decision(index, ebpm, float(time_per_m[feasible].min()))

    def _decision(self, index, ebpm, fastest_time_per_m):
        # type: (int, float, float) -> Decision
        """The Decision record of pair index (objective: see the class doc)."""
        profile, j_per_m, time_per_m = self.profile, self._j_per_m, self._time_per_m
        assert j_per_m is not None and time_per_m is not None, 'a decision before the pairs were priced'
        per_metre = float(j_per_m[index])
        epsilon = max(0.0, per_metre - max(ebpm, 0.0))
        objective = float(time_per_m[index]) / fastest_time_per_m - 1.0 + self.settings.omega * epsilon
        return Decision(profile.pair_f_hz[index], profile.pair_s_max_mps[index], profile.pair_power_w[index],
                        profile.pair_rd_m[index], per_metre, epsilon, objective, ebpm, self.settings.rd_des_m,
                        True, self.name, 'exact', index)

    def _redecide(self, state):
        decision = self._choose(state)
        if decision.same_pair(self.current) or self._keep_current(decision):
            return None
        return self._accept(decision, state)

    def _keep_current(self, candidate):
        # type: (Decision) -> bool
        """Hysteresis: keep the current pair if it still fits and the candidate is faster by little."""
        current, j_per_m, time_per_m = self.current, self._j_per_m, self._time_per_m
        assert current is not None and j_per_m is not None and time_per_m is not None, 'nothing to keep'
        index = current.pair_index
        if j_per_m[index] > max(candidate.budget_j_per_m, 0.0):
            return False
        feasible = self.profile.pair_rd_m <= self.settings.rd_des_m
        current_objective = float(time_per_m[index]) / float(time_per_m[feasible].min()) - 1.0
        return current_objective - candidate.objective <= self.settings.cal_hysteresis


POLICIES = {cls.name: cls for cls in (OffPolicy, FixedPolicy, EnergyEfficientPolicy, Pecc0Policy,
                                      PeccDeltaPolicy, CalibratedPolicy)}


def carries_power_ratio(mode):
    # type: (str) -> bool
    """Whether the policy of mode measures the robot's power ratio and starts the next task from it."""
    return mode == CalibratedPolicy.name


def make_policy(profile, settings, power_ratio_prior=1.0):
    # type: (Profile, Settings, float) -> Policy
    """The policy of settings.mode; power_ratio_prior: PECC-cal's k_P before it has measured any (the
    ratio the robot's last task measured, else 1)."""
    if carries_power_ratio(settings.mode):
        return CalibratedPolicy(profile, settings, power_ratio_prior)
    return POLICIES[settings.mode](profile, settings)
