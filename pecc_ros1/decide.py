"""Which (f, s_max) pair: PECC's optimisation and the energy-efficient (EE) baseline.

PECC (paper Eq. 1-7) over the pairs p_i = (f_i, s_i) of a profile:

    minimise   (f_max - f)/f_max + (S_max - s_max)/S_max + omega * epsilon          (Eq. 1)
    subject to exactly one pair chosen (x_i binary, sum x_i = 1)                    (Eq. 2-4)
               RD^e(f, s_max) <= RD_des                                             (Eq. 5)
               P^e(f, s_max) / s_max <= E_bpm + epsilon,   epsilon >= 0             (Eq. 6-7)

For a chosen pair the best epsilon is max(0, J/m - E_bpm), so the problem is a one-hot choice: the
exact solver evaluates that objective for every RD-feasible pair and takes the minimum (vectorised
numpy, microseconds). The MILP through PuLP + CBC is the paper's formulation, kept as the reference.

Tie rule (both solvers): among pairs whose objective is within OBJECTIVE_TIE_TOL of the optimum, take
the one with the lowest predicted J/m, then the highest s_max, then the highest f.

Edge cases, chosen so that a control loop never has to handle an exception:
- No pair meets RD_des: the pair with the smallest RD is returned with rd_feasible = False.
- E_bpm <= 0 (budget spent): treated as 0; every joule per metre is reserve, so with omega > 0 the
  choice leans to the least-energy pairs; budget_feasible is False.
- E_bpm = +inf (nothing left to drive, or no budget constraint): the fastest RD-feasible pair.
- NaN inputs are a programming error and raise ValueError (callers validate their state first).
- omega outside [0, OMEGA_MAX] raises ValueError. OMEGA_MAX = 1000 per J/m is the range pecc_node's
  dynamic_reconfigure accepts (cfg/PECC.cfg), so pecc_solve answers what the node would. It is no loss:
  the time terms span at most 2, so at omega = 1000 a reserve of 2 mJ/m already outweighs them and a
  larger omega picks the same pair; while omega = inf gives inf x 0 = NaN objectives and omega near
  1e308 overflows them and CBC's coefficient range (CBC then calls the model infeasible).
"""
import math
from typing import Optional

import numpy as np

from pecc_ros1.profile import Profile

OBJECTIVE_TIE_TOL = 1e-9
POLICY_PECC = 'pecc'
POLICY_EE = 'ee'
POLICY_FIXED = 'fixed'
SOLVER_EXACT = 'exact'
SOLVER_MILP = 'milp'
OMEGA_MAX = 1000.0  # per J/m: cfg/PECC.cfg's range for omega; see the module docstring


class Decision(object):
    """The outcome of one choice, with what the profile predicts for it."""

    __slots__ = ('f_hz', 's_max_mps', 'power_w', 'rd_m', 'j_per_m', 'epsilon_j_per_m', 'objective',
                 'budget_j_per_m', 'rd_des_m', 'rd_feasible', 'policy', 'solver', 'pair_index')

    def __init__(self, f_hz, s_max_mps, power_w, rd_m, j_per_m, epsilon_j_per_m, objective,
                 budget_j_per_m, rd_des_m, rd_feasible, policy, solver, pair_index):
        self.f_hz = float(f_hz)
        self.s_max_mps = float(s_max_mps)
        self.power_w = float(power_w)
        self.rd_m = float(rd_m)
        self.j_per_m = float(j_per_m)
        self.epsilon_j_per_m = float(epsilon_j_per_m)
        self.objective = float(objective)
        self.budget_j_per_m = float(budget_j_per_m)
        self.rd_des_m = float(rd_des_m)
        self.rd_feasible = bool(rd_feasible)
        self.policy = policy
        self.solver = solver
        self.pair_index = int(pair_index)

    @property
    def budget_feasible(self):
        # type: () -> bool
        """True when the pair's predicted J/m fits E_bpm without reserve."""
        return self.epsilon_j_per_m <= 0.0

    def same_pair(self, other):
        # type: (Optional[Decision]) -> bool
        return other is not None and other.f_hz == self.f_hz and other.s_max_mps == self.s_max_mps

    def as_dict(self):
        """JSON-ready record (pecc_solve --json, the ledger, status)."""
        record = {name: getattr(self, name) for name in self.__slots__}
        record['budget_feasible'] = self.budget_feasible
        for name in ('budget_j_per_m',):
            if math.isinf(record[name]):
                record[name] = None  # JSON has no infinity
        return record

    def __repr__(self):
        return ('Decision(%s f=%.4g GHz s_max=%.3g m/s P=%.3g W RD=%.3g m J/m=%.4g eps=%.3g rd_ok=%s)'
                % (self.policy, self.f_hz / 1e9, self.s_max_mps, self.power_w, self.rd_m, self.j_per_m,
                   self.epsilon_j_per_m, self.rd_feasible))


def _check_inputs(rd_des_m, budget_j_per_m, omega):
    if math.isnan(rd_des_m) or math.isnan(budget_j_per_m) or math.isnan(omega):
        raise ValueError('rd_des_m, budget_j_per_m and omega must not be NaN')
    check_omega(omega)


def check_omega(omega):
    # type: (float) -> None
    """ValueError unless 0 <= omega <= OMEGA_MAX (see the module docstring for the bound)."""
    if not 0.0 <= omega <= OMEGA_MAX:
        raise ValueError('omega must be within [0, %g] (per J/m), got %g' % (OMEGA_MAX, omega))


def time_terms(profile):
    # type: (Profile) -> np.ndarray
    """(f_max - f)/f_max + (S_max - s_max)/S_max for every pair (paper Eq. 1, first two terms)."""
    return ((profile.f_max_hz - profile.pair_f_hz) / profile.f_max_hz
            + (profile.s_max_limit_mps - profile.pair_s_max_mps) / profile.s_max_limit_mps)


def pair_objectives(profile, budget_j_per_m, omega, j_per_m=None):
    # type: (Profile, float, float, Optional[np.ndarray]) -> np.ndarray
    """Objective of Eq. 1 for every pair with its optimal epsilon = max(0, J/m - E_bpm)."""
    per_metre = profile.pair_j_per_m if j_per_m is None else j_per_m
    epsilon = np.maximum(0.0, per_metre - max(budget_j_per_m, 0.0))
    return time_terms(profile) + omega * epsilon


def _tie_break(candidates, objectives, j_per_m, profile):
    # type: (np.ndarray, np.ndarray, np.ndarray, Profile) -> int
    """Index of the pair chosen among candidate indices by the documented tie rule."""
    best = objectives[candidates].min()
    tied = candidates[objectives[candidates] <= best + OBJECTIVE_TIE_TOL]
    if tied.size == 1:
        return int(tied[0])
    # np.lexsort sorts by the last key first: lowest J/m, then highest s_max, then highest f.
    order = np.lexsort((-profile.pair_f_hz[tied], -profile.pair_s_max_mps[tied], j_per_m[tied]))
    return int(tied[order[0]])


def _smallest_rd_index(profile, j_per_m):
    # type: (Profile, np.ndarray) -> int
    rd = profile.pair_rd_m
    tied = np.flatnonzero(rd <= rd.min() + 1e-12)
    return _tie_break(tied, rd, j_per_m, profile)


def _make(profile, index, budget_j_per_m, rd_des_m, omega, policy, solver, j_per_m, rd_feasible):
    epsilon = max(0.0, float(j_per_m[index]) - max(budget_j_per_m, 0.0))
    objective = float(time_terms(profile)[index]) + omega * epsilon
    return Decision(profile.pair_f_hz[index], profile.pair_s_max_mps[index], profile.pair_power_w[index],
                    profile.pair_rd_m[index], j_per_m[index], epsilon, objective, budget_j_per_m, rd_des_m,
                    rd_feasible, policy, solver, index)


MILP_OBJECTIVE_RTOL = 1e-6  # CBC's objective value against Eq. 1 evaluated here: CBC's float tolerances


def _milp_index(profile, rd_des_m, budget_j_per_m, omega, per_metre, feasible, objectives):
    """The pair of CBC's optimum; where other pairs reach the same objective, the tie rule picks among them,
    as in the exact solver. A suboptimal answer from CBC stays suboptimal here (its ties are its own)."""
    from pecc_ros1.decide_milp import solve_milp  # PuLP only when asked for
    solution = solve_milp(profile, rd_des_m, budget_j_per_m, omega, per_metre)
    tolerance = MILP_OBJECTIVE_RTOL * max(1.0, abs(solution.objective))
    if abs(objectives[solution.index] - solution.objective) > tolerance:
        raise RuntimeError('CBC reports objective %.9g for pair %d, Eq. 1 gives %.9g'
                           % (solution.objective, solution.index, objectives[solution.index]))
    tied = feasible[np.abs(objectives[feasible] - solution.objective) <= tolerance]
    return _tie_break(tied, objectives, per_metre, profile)


def choose_pecc(profile, rd_des_m, budget_j_per_m, omega=1.0, solver=SOLVER_EXACT, j_per_m=None):
    # type: (Profile, float, float, float, str, Optional[np.ndarray]) -> Decision
    """PECC's pair for RD_des [m] and the per-metre budget E_bpm [J/m] (paper Eq. 1-7).

    j_per_m overrides the profile's P^e/s_max per pair (calibrated estimates); default the profile's.
    """
    _check_inputs(rd_des_m, budget_j_per_m, omega)
    per_metre = profile.pair_j_per_m if j_per_m is None else np.asarray(j_per_m, dtype=float)
    feasible = np.flatnonzero(profile.pair_rd_m <= rd_des_m)
    if feasible.size == 0:
        index = _smallest_rd_index(profile, per_metre)
        return _make(profile, index, budget_j_per_m, rd_des_m, omega, POLICY_PECC, solver, per_metre, False)
    objectives = pair_objectives(profile, budget_j_per_m, omega, per_metre)
    if solver == SOLVER_EXACT:
        index = _tie_break(feasible, objectives, per_metre, profile)
    elif solver == SOLVER_MILP:
        index = _milp_index(profile, rd_des_m, budget_j_per_m, omega, per_metre, feasible, objectives)
    else:
        raise ValueError('unknown solver %r (exact or milp)' % solver)
    return _make(profile, index, budget_j_per_m, rd_des_m, omega, POLICY_PECC, solver, per_metre, True)


def choose_ee(profile, rd_des_m, j_per_m=None):
    # type: (Profile, float, Optional[np.ndarray]) -> Decision
    """The energy-efficient baseline: the least P^e/s_max pair with RD^e <= RD_des.

    Ties: highest s_max, then highest f. No RD-feasible pair: the smallest-RD pair, rd_feasible False.
    """
    _check_inputs(rd_des_m, math.inf, 0.0)
    per_metre = profile.pair_j_per_m if j_per_m is None else np.asarray(j_per_m, dtype=float)
    feasible = np.flatnonzero(profile.pair_rd_m <= rd_des_m)
    if feasible.size == 0:
        index = _smallest_rd_index(profile, per_metre)
        rd_feasible = False
    else:
        index = _tie_break(feasible, per_metre, per_metre, profile)
        rd_feasible = True
    return _make(profile, index, math.inf, rd_des_m, 0.0, POLICY_EE, SOLVER_EXACT, per_metre, rd_feasible)


def choose_fixed(profile, f_hz, s_max_mps, rd_des_m=math.inf):
    # type: (Profile, float, float, float) -> Decision
    """A fixed pair, snapped to the nearest table entry, with its predictions."""
    i, j = profile.index_of(f_hz, s_max_mps)
    index = i * profile.s_max_mps.size + j
    per_metre = profile.pair_j_per_m
    rd_ok = bool(profile.pair_rd_m[index] <= rd_des_m)
    return _make(profile, index, math.inf, rd_des_m, 0.0, POLICY_FIXED, SOLVER_EXACT, per_metre, rd_ok)


def budget_j_per_m(energy_available_j, remaining_distance_m):
    # type: (float, float) -> float
    """E_bpm = E_avail / d_r [J/m]; +inf when nothing is left to drive and energy remains, 0 when spent."""
    if energy_available_j <= 0.0:
        return 0.0
    if remaining_distance_m <= 0.0:
        return math.inf
    return energy_available_j / remaining_distance_m
